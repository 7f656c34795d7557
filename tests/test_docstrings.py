"""numpydoc validation of the public API, for the sections python-control's
own factories have.

The numpydoc error codes checked (numpydoc.validate.ERROR_MSGS):

- GL08  the object has no docstring
- SS01  no summary
- PR01  parameters not documented      } the parameter documentation
- PR02  unknown parameters documented  } matches the signature
- PR07  a parameter without a description
- RT01  no Returns section (functions)
- EX01  no Examples section

Style codes (line lengths, punctuation, "See Also") are not checked.
"""

import warnings

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

import flc_blocks as fb

CODES = ("GL08", "SS01", "PR01", "PR02", "PR07", "RT01", "EX01")

#: The 0.2 names (tests/test_api.py, NEW), whether or not in __all__.
NEW = ("controller", "sample", "measurement_noise", "perturbed_plant",
       "scaled_learner", "Controller", "ClosedLoop")
#: Kept for 0.1's code, each with a one-line docstring naming its
#: replacement (tests/test_api.py, test_deprecated_functions_warn).
DEPRECATED = ("sensor", "learner_loop")

PUBLIC = [name for name in dict.fromkeys(fb.__all__ + list(NEW))
          if callable(getattr(fb, name)) and name not in DEPRECATED]

@pytest.mark.parametrize("name", PUBLIC)
def test_numpydoc_sections(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # unknown sections
        obj = getattr(fb, name)         # by where it is defined: the name
        result = numpydoc_validate.validate(  # may also be a submodule's
            f"{obj.__module__}.{obj.__qualname__}")
    errors = [f"{code}: {message}" for code, message in result["errors"]
              if code in CODES]
    assert not errors, f"flc_blocks.{name}: " + "; ".join(errors)
