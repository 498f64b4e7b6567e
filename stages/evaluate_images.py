"""Pipeline stage evaluate_images (see srcurvann.pipeline.STAGES)."""
from srcurvann.pipeline import stage_main


def main(argv=None):
    return stage_main("evaluate_images", argv)


if __name__ == "__main__":
    raise SystemExit(main())
