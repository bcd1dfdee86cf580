"""``python -m hicms.report``."""

import sys

from hicms.report.main import main

sys.exit(main())
