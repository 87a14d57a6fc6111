"""`python -m fem_ribbon ...` is the fem-ribbon command."""
import sys

from .cli import main

sys.exit(main())
