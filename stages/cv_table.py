"""Pipeline stage cv_table (see srcurvann.pipeline.STAGES)."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("cv_table", argv)


if __name__ == "__main__":
    raise SystemExit(main())
