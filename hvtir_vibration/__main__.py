"""Entry point of ``python -m hvtir_vibration``."""
import sys

from hvtir_vibration.cli import main

sys.exit(main())
