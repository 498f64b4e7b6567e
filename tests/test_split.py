import pytest

from srcurvann.dataset.split import assign_splits


def test_split_by_model_counts_and_disjoint():
    names = [f"model{i:03d}" for i in range(100)]
    s = assign_splits(names, test_fraction=0.15, val_fraction=0.1, seed=0)
    groups = {k: {n for n, v in s.items() if v == k} for k in ("train", "val", "test")}
    assert len(groups["test"]) == 15 and len(groups["val"]) == 9 and len(groups["train"]) == 76
    assert not (groups["test"] & groups["train"]) and not (groups["val"] & groups["train"])
    assert set(s) == set(names)


def test_split_deterministic_and_order_free():
    names = [f"m{i}" for i in range(30)]
    a = assign_splits(names, test_fraction=0.2, val_fraction=0.1, seed=4)
    b = assign_splits(list(reversed(names)), test_fraction=0.2, val_fraction=0.1, seed=4)
    assert a == b
    c = assign_splits(names, test_fraction=0.2, val_fraction=0.1, seed=5)
    assert a != c


def test_adding_a_model_moves_few():
    names = [f"m{i}" for i in range(200)]
    a = assign_splits(names, test_fraction=0.15, val_fraction=0.1, seed=0)
    b = assign_splits(names + ["new"], test_fraction=0.15, val_fraction=0.1, seed=0)
    moved = sum(a[n] != b[n] for n in names)
    assert moved <= 3


def test_small_sets_still_get_a_test_model():
    s = assign_splits(["a", "b", "c"], test_fraction=0.15, val_fraction=0.1, seed=0)
    assert sorted(s.values()).count("test") == 1
    assert assign_splits(["a", "b"], test_fraction=1.0, val_fraction=0.1, seed=0) == {"a": "test", "b": "test"}


def test_source_folds_keep_each_group_whole_and_balance_the_folds():
    from srcurvann.dataset.split import source_folds, source_group

    pattern = "^(shrec07-[a-z]+|tosca|[a-z0-9]+)"
    assert source_group("shrec07-ant-3", pattern) == "shrec07-ant"
    assert source_group("tosca5k-cat0", pattern) == source_group("tosca-cat1", pattern) == "tosca"
    assert source_group("ycb-apple", pattern) == "ycb" and source_group("_x", pattern) == "_x"
    names = ([f"shrec07-{c}-{i}" for c in ("ant", "cup", "vase", "fish") for i in range(6)]
             + [f"ycb-{i}" for i in range(10)] + ["tosca-cat0", "tosca5k-cat0", "thingi-teddy"])
    f = source_folds(names, k=3, pattern=pattern, seed=0)
    assert set(f) == set(names) and {v[1] for v in f.values()} == {0, 1, 2}
    by_group = {}
    for n, (g, k) in f.items():
        by_group.setdefault(g, set()).add(k)
    assert all(len(v) == 1 for v in by_group.values())          # no group straddles two folds
    sizes = sorted(sum(1 for v in f.values() if v[1] == k) for k in range(3))
    assert sizes[-1] - sizes[0] <= 6                             # as balanced as whole groups allow
    assert f == source_folds(list(reversed(names)), k=3, pattern=pattern, seed=0)
    with pytest.raises(ValueError, match="source groups"):
        source_folds(["a-1", "a-2"], k=2, pattern=pattern, seed=0)
