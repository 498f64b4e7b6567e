"""Augment patch images into WebDataset shards split by model."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("augment", argv)


if __name__ == "__main__":
    raise SystemExit(main())
