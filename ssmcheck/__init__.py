"""ssmcheck: offline audit of collaborative-robot logs against the combined SSM+PFL bound.

The bound is Lucci, Lacevic, Zanchettin & Rocco (IEEE RA-L 2020) with ISO/TS 15066
Annex A force limits; see docs/method.md.
"""

__version__ = "0.2.0"
