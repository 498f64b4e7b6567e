import pytest

from srcurvann.core.config import ConfigError, load_params
from conftest import REPO, TINY


def test_repo_params_fit_the_schema():
    cfg = load_params(REPO / "params.yaml")
    assert cfg.perforate.n_holes == 5
    assert cfg.perforate.max_fraction == pytest.approx(0.1)
    assert ".off" in cfg.select.extensions  # YAML 1.1 would read a bare off as false


@pytest.mark.parametrize("override", [f"{k}={v}" for k, v in TINY.items()]
                         + ["run.scheduler=local", "run.scheduler=tcp://10.0.0.1:8786",
                            "select.extensions=[.obj,.ply]", "perforate.splits=[test,val]",
                            "data.source=../shared/meshes/dev", "select.keep_largest_component=true",
                            "roi_pairs.hole_sets=[{n_holes: 5}, {n_holes: 30, min_fraction: 0.005, "
                            "max_fraction: 0.02}]", "roi_pairs.resolutions=[1.0,0.5,0.25,4.0]",
                            "train.schedule=cosine", "train.ema=0.999", "repair.max_hole_edges=300",
                            "repair.max_hole_diameter=0.05", "repair.keep_border=True",
                            "train.curvunet.generator={ch: 16, max_ch: 128, levels: 5}"])
def test_documented_overrides_apply(override):
    key, value = override.split("=", 1)
    cfg = load_params(REPO / "params.yaml", [override])
    node = cfg
    for part in key.split("."):
        node = node[part]
    assert str(node).replace("'", "").replace(" ", "") == value.replace(" ", "") or node == type(node)(value)


def test_unknown_key_is_named(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text((REPO / "params.yaml").read_text() + "\nperforate_typo: 3\n")
    with pytest.raises(ConfigError, match="perforate_typo"):
        load_params(p)
    with pytest.raises(ConfigError, match="select.nonsense"):
        load_params(REPO / "params.yaml", ["select.nonsense=1"])


def test_wrong_type_is_named():
    with pytest.raises(ConfigError, match="perforate.n_holes"):
        load_params(REPO / "params.yaml", ["perforate.n_holes=five"])


def test_missing_value_is_named(tmp_path):
    text = (REPO / "params.yaml").read_text().replace("  max_retries: 10\n", "")
    p = tmp_path / "params.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match="perforate.max_retries"):
        load_params(p)


def test_bad_override_syntax():
    with pytest.raises(ConfigError, match="key=value"):
        load_params(REPO / "params.yaml", ["perforate.n_holes"])


def test_params_are_read_only():
    cfg = load_params(REPO / "params.yaml")
    with pytest.raises(Exception):
        cfg.seed = 3


def test_the_package_defaults_are_the_repository_params_in_a_checkout():
    from srcurvann.core.config import package_params

    assert package_params() == REPO / "params.yaml"
