"""growcli: headless batch generator of grown shapes (Combaz & Neyret 2006)."""

__version__ = "0.1.0"
