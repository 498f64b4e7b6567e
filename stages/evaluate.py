"""Hausdorff metrics, tables and figures of every repair."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("evaluate", argv)


if __name__ == "__main__":
    raise SystemExit(main())
