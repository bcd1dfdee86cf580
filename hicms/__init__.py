"""hicms: hierarchical multi-agent RL for cross-domain mission scheduling in multi-domain satellite networks."""

from hicms.version import __version__

__all__ = ["__version__"]
