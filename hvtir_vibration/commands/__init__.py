"""One module per command of ``python -m hvtir_vibration``."""
