import sys
from pathlib import Path

# make tests/reproduce/reproduce_helpers.py importable (no __init__.py here)
sys.path.insert(0, str(Path(__file__).parent))
