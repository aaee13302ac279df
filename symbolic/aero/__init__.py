"""Unsteady aerodynamics (DESIGN.md §4). So far: Wagner's indicial response with two lag
states (R. T. Jones's coefficients), the exact Wagner and Theodorsen functions, and the
2-D section model used to validate them. The lifting line on Aerobat's strips and its
coupling into the plant are the rest of issue 3."""
