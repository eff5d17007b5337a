"""Make the service tests' helper module importable (pytest's importlib mode does not touch sys.path)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
