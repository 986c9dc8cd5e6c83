"""Modal analysis of linearized turbine models: modes, multi-blade coordinates, Campbell diagrams.

- :mod:`.modes`: eigenvalues of a state matrix as named modes (frequency, damping), shared by the backends.
- :mod:`.mbc3`: Bir's multi-blade coordinate transformation of periodic rotor models and azimuth averaging.
- :mod:`.campbell`: eigen-analysis of the averaged non-rotating model, mode identification, mode tracking.
- :mod:`.floquet`: numerical Floquet analysis (monodromy matrix), the independent check of MBC3.
- :mod:`.lin_files`: strict reader of OpenFAST v5 ``.lin`` linearization files.
"""
