"""Segment, parametrize and render curvature images with hole masks."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("patches", argv)


if __name__ == "__main__":
    raise SystemExit(main())
