import sys
from pathlib import Path

# The co-simulation package lives beside the tests, not installed.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
