import os

os.environ.setdefault("MPLBACKEND", "Agg")

from hypothesis import settings

# CI must give the same verdict on every run: the property tests draw the same examples each time
# (derandomized); set HYPOTHESIS_PROFILE=explore locally to search fresh random cases.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
