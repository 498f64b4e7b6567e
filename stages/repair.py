"""Repair every perforated test mesh with every method in repair.methods."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("repair", argv)


if __name__ == "__main__":
    raise SystemExit(main())
