"""How the shipped prior is made beyond the train stage: the fitted fairing loss and the on-policy
collection of repair-time ROIs (:mod:`.fairing`). It sits above the repair, whose passes it
records."""
