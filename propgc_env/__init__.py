"""propgc: proportional gravity compensation for compliant humanoids (Wong, Ayusawa, Yoshida).

Importing the package registers the Gymnasium environments (``propgc_env/...``).
"""

__version__ = "0.1.0"

from . import envs  # noqa: E402,F401  (registers the Gymnasium environments)
