"""Punch farthest-point-seeded holes into the test meshes."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("perforate", argv)


if __name__ == "__main__":
    raise SystemExit(main())
