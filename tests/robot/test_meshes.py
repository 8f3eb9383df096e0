from dawr_mj.robot.meshes import (
    BELOW_DEPTH,
    link_meshes,
    mesh_files,
    missing_meshes,
    package_roots,
    resolve_uri,
)
from dawr_mj.robot.registry import example_robot_data_dir, known_robots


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


def _file(path, text="solid t\nendsolid t\n"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_package_folders_are_tried_in_the_documented_order(tmp_path):
    """mesh_dirs (DIR/PKG, then DIR), beside the URDF, below it, an ancestor named PKG, beside an
    ancestor: each candidate holds the file, and removing the winner hands it to the next."""
    urdf = _file(tmp_path / "top" / "pkg_x" / "robots" / "arm" / "arm.urdf", "<robot/>")
    here = urdf.parent
    extra = tmp_path / "extra"
    candidates = [
        extra / "pkg" / "m.stl",  # robot.mesh_dirs: DIR/PKG/rest
        extra / "m.stl",  # robot.mesh_dirs: DIR/rest
        here / "pkg" / "m.stl",  # beside the URDF
        here / "vendor" / "pkg" / "m.stl",  # two levels below
        here / "a" / "b" / "pkg" / "m.stl",  # three levels below
        tmp_path / "top" / "pkg_x" / "pkg" / "m.stl",  # beside an ancestor of the URDF's folder
        tmp_path / "top" / "pkg" / "m.stl",  # beside a further ancestor
    ]
    for path in candidates:
        _file(path)
    for expected in candidates:
        assert resolve_uri("package://pkg/m.stl", urdf, mesh_dirs=[extra]) == expected
        expected.unlink()
    assert resolve_uri("package://pkg/m.stl", urdf, mesh_dirs=[extra]) is None
    # the ROS layout: the URDF inside the package folder, which is the root (not its parent)
    _file(tmp_path / "top" / "m.stl")
    assert resolve_uri("package://pkg_x/m.stl", urdf) is None
    _file(tmp_path / "top" / "pkg_x" / "m.stl")
    assert resolve_uri("package://pkg_x/m.stl", urdf) == tmp_path / "top" / "pkg_x" / "m.stl"


def test_a_package_named_like_a_plain_folder_is_relative_to_the_urdf(tmp_path):
    urdf = _file(tmp_path / "franka_panda" / "panda.urdf", "<robot/>")
    mesh = _file(tmp_path / "franka_panda" / "meshes" / "collision" / "link0.obj", "v 0 0 0\n")
    assert resolve_uri("package://meshes/collision/link0.obj", urdf) == mesh
    assert resolve_uri("meshes/collision/link0.obj", urdf) == mesh


def test_the_search_below_the_urdf_stops_at_its_depth_and_skips_hidden_folders(tmp_path):
    assert BELOW_DEPTH == 3
    urdf = _file(tmp_path / "arm.urdf", "<robot/>")
    _file(tmp_path / "a" / "b" / "c" / "pkg" / "deep.stl")  # four levels below
    _file(tmp_path / ".cache" / "pkg" / "hidden.stl")
    assert resolve_uri("package://pkg/deep.stl", urdf) is None
    assert resolve_uri("package://pkg/hidden.stl", urdf) is None
    found = _file(tmp_path / "a" / "b" / "pkg" / "deep.stl")
    assert resolve_uri("package://pkg/deep.stl", urdf) == found


def test_a_uri_never_leads_out_of_its_package_folder(tmp_path):
    urdf = _file(tmp_path / "robot" / "arm.urdf", "<robot/>")
    _file(tmp_path / "robot" / "pkg" / "meshes" / "a.stl")
    secret = _file(tmp_path / "robot" / "secret.stl")
    inside = tmp_path / "robot" / "pkg" / "meshes" / "a.stl"
    assert resolve_uri("package://pkg/meshes/../meshes/a.stl", urdf) == inside  # stays inside: fine
    for uri in (
        "package://pkg/../secret.stl",
        "package://pkg/meshes/../../secret.stl",
        f"package://pkg/{secret}",  # an absolute rest
        "package://../robot/secret.stl",
        "package://./secret.stl",
        "package:///secret.stl",
    ):
        assert resolve_uri(uri, urdf) is None, uri
    # nor out of a folder of robot.mesh_dirs
    extra = tmp_path / "robot" / "extra"
    extra.mkdir()
    assert resolve_uri("package://extra/../secret.stl", urdf, mesh_dirs=[extra]) is None
    assert package_roots("..", urdf) == [] and package_roots("", urdf) == []


def test_mesh_files_lists_each_link_and_uri_once_with_where_it_was_looked_for(tmp_path):
    urdf = tmp_path / "arm.urdf"
    stl = _file(tmp_path / "meshes" / "a.stl")
    urdf.write_text(
        "<robot name='r'><link name='l'>"
        "<visual><geometry><mesh filename='package://meshes/a.stl'/></geometry></visual>"
        "<visual><geometry><mesh filename='package://gone/b.stl'/></geometry></visual>"
        "<collision><geometry><mesh filename='package://gone/b.stl'/></geometry></collision>"
        "</link></robot>"
    )
    files = mesh_files(urdf)
    assert [(m.link, m.uri, m.path) for m in files] == [
        ("l", "package://meshes/a.stl", stl), ("l", "package://gone/b.stl", None)
    ]
    (missing,) = missing_meshes(urdf)
    assert missing.looked_for == (
        f"b.stl in a folder named gone beside {tmp_path}, up to 3 levels below it, or above it"
    )
