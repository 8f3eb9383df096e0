from dawr_mj.meshes import link_meshes, resolve_uri
from dawr_mj.robots import example_robot_data_dir, known_robots


def test_package_uris_resolve_inside_the_example_robot_data_share_folder():
    panda = known_robots()["panda"].urdf
    uri = "package://example-robot-data/robots/panda_description/meshes/collision/link0.stl"
    expected = example_robot_data_dir() / "panda_description/meshes/collision/link0.stl"
    assert resolve_uri(uri, panda) == expected
    assert resolve_uri("package://no-such-package/x.stl", panda) is None
    assert resolve_uri("../meshes/collision/link0.stl", panda).name == "link0.stl"
    assert resolve_uri(f"file://{panda}", panda) == panda


def test_collada_visuals_are_replaced_by_stl_twins():
    meshes, missing = link_meshes(known_robots()["panda"].urdf)
    assert missing == []
    assert all(m.path.suffix == ".stl" and m.path.is_file() for m in meshes)
    by_link = {m.link: m for m in meshes}
    assert by_link["panda_link3"].path.parent.name == "collision"  # twin of visual/link3.dae
    assert {"panda_link0", "panda_link7", "panda_hand", "panda_leftfinger"} <= set(by_link)


def test_links_with_only_collada_meshes_are_reported():
    meshes, missing = link_meshes(known_robots()["kinova"].urdf)
    assert meshes == [] and "j2s6s200_link_1" in missing
