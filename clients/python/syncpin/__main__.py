"""``python -m syncpin``: the same as the ``syncpin`` command."""

import sys

from .cli import main

sys.exit(main())
