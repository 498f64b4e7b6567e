"""One hole, below both the repair and the datasets that train its image source: the coarse fill
(:mod:`.fill`), hole sizes and selection (:mod:`.holes`), a hole's context and region of interest
(:mod:`.context`), its curvature image and how a completed image decodes to a target
(:mod:`.image`), and what an image source must provide (:mod:`.source`).

The repair (:mod:`srcurvann.repair`) and the ``roi_pairs`` stage (:mod:`srcurvann.dataset.roi_pairs`)
both render a hole through these functions, so a network is trained on exactly the images the
repair shows it.
"""
