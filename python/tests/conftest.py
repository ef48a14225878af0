import sys
from pathlib import Path

# The Python pure pursuit lives with the examples.
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples" / "python"))
