"""Input checks and shared drawing helpers of the plotting modules.

matplotlib is imported inside the functions that need it, so that this package
imports without it.
"""


def import_pyplot():
    """Return :mod:`matplotlib.pyplot`, or raise an ImportError that says how."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(
            "Plotting needs matplotlib: pip install 'shiftnmf[plot]' (or pip "
            "install matplotlib)."
        ) from None
    return plt
