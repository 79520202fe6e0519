import sys
from pathlib import Path

# make tests/lti/lti_models.py importable as a plain module (no __init__.py here)
sys.path.insert(0, str(Path(__file__).parent))
