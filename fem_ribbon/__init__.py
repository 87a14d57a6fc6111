"""fem_ribbon: equilibria of thin elastic ribbons and rods with FEniCSx (Dias & Audoly's model)."""
__version__ = "0.1.0"
__all__ = ["__version__"]
