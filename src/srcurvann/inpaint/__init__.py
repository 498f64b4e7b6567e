"""Image inpainters behind one interface (:mod:`srcurvann.inpaint.base`): learned networks
(:mod:`.nets`) and classical methods (:mod:`.classical`), selected by name; model files
(:mod:`.modelfile`) loaded by :func:`load_model`."""
from srcurvann.inpaint.base import Inpainter  # noqa: F401
from srcurvann.inpaint.factory import available, get_inpainter, load_model  # noqa: F401
