"""mpisph: MPI-parallel weakly compressible SPH for laboratory wave flumes."""

__version__ = "0.1.0"
