"""Modal analysis shared by the backends: eigenvalues of linearized models as named modes."""
