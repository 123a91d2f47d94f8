"""servonet: image-guided joint-velocity control of a Meca500 arm by CNNs."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("servonet")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
