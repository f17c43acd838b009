"""tegap: the Transient Elasticity (TE) model of thixotropic yield-stress fluids across a 1D shear gap."""

__version__ = "0.1.0"
