import dawr_mj


def test_every_public_name_resolves():
    for name in dawr_mj.__all__:
        assert getattr(dawr_mj, name) is not None, name
