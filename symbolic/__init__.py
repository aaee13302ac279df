"""aerobat.symbolic — the 14-DoF reduced-order model of Aerobat in its guard, in CasADi.

Entry points: :func:`derive` (configuration -> :class:`Model`), :func:`load_model`.
"""
