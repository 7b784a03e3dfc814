"""The Python module against the C++ API: the same images byte for byte, the same errors."""

import ast
import json
import os
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import phongcl
from conftest import HEIGHT, WIDTH, as_float32, gbuffer_arrays, image_bytes, scene_keys

TOOL = os.environ.get("PHONGCL_TOOL")
BLENDER_EXR = os.environ.get("PHONGCL_BLENDER_EXR")
BUILD_DIR = os.environ.get("PHONGCL_BUILD_DIR")


def run_tool(*args):
    if not TOOL:
        pytest.skip("PHONGCL_TOOL (the phongcl tool, set by ctest) is not set")
    done = subprocess.run([TOOL, *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def write_scene(path, keys):
    path.write_text(json.dumps(keys))
    return path


def non_contiguous(a):
    """The same values through a strided view: every other column of a wider array, with
    the components reversed twice (a negative stride), in Fortran order."""
    wide = np.zeros((a.shape[0], 2 * a.shape[1]) + a.shape[2:], dtype=a.dtype, order="F")
    wide[:, ::2] = a[..., ::-1] if a.ndim == 3 else a
    view = wide[:, ::2]
    view = view[..., ::-1] if a.ndim == 3 else view
    assert not view.flags.c_contiguous and np.shares_memory(view, wide)
    return view


@pytest.mark.parametrize("mode,aov", [("precise", False), ("fast", False), ("reference", True)])
def test_images_equal_the_tools_byte_for_byte(tmp_path, context, scene, arrays, mode, aov):
    f32 = as_float32(arrays)
    from_f32 = phongcl.GBuffer(**f32)
    from_f64 = phongcl.GBuffer(positions=arrays["positions"], normals=arrays["normals"],
                               material=arrays["material"].astype(np.float64),
                               colour_passes=arrays["colour_passes"])
    from_views = phongcl.GBuffer(
        positions=non_contiguous(arrays["positions"]), normals=non_contiguous(arrays["normals"]),
        material=non_contiguous(arrays["material"]),
        colour_passes={"DiffCol": non_contiguous(arrays["colour_passes"]["DiffCol"])})
    for g in (from_f64, from_views):  # the one copy is float32's rounding, nothing else
        assert np.array_equal(g.positions, f32["positions"], equal_nan=True)
        assert np.array_equal(g.normals, f32["normals"])
        assert np.array_equal(g.material, np.where(f32["material"] < 0, -1, f32["material"]))
    assert np.array_equal(from_f32.material, f32["material"])  # int32 as it is

    results = [context.shade(g, scene, mode=mode, aov=aov) for g in (from_f32, from_f64, from_views)]
    image, channels, stats = results[0]
    assert image.shape == (HEIGHT, WIDTH, len(channels)) and image.dtype == np.float32
    assert channels[:3] == ["R", "G", "B"] and len(channels) == (12 if aov else 3)
    assert stats.pairs_total > 0
    assert np.isfinite(image).all() and image[..., :3].max() > 0.1
    for other in results[1:]:
        assert other.channels == channels and image_bytes(other.image) == image_bytes(image)

    # The C++ API on the same inputs: the tool reads the G-buffer this module wrote and
    # shades it; its EXR holds the same floats, and save_image writes the same file.
    phongcl.save_gbuffer(from_views, str(tmp_path / "g.exr"))
    write_scene(tmp_path / "s.json", scene_keys())
    run_tool("render", "--gbuffer", tmp_path / "g.exr", "--scene", tmp_path / "s.json",
             "--out", tmp_path / "tool.exr", "--mode", mode, *(["--aov"] if aov else []))
    tool_image, tool_channels = phongcl.load_image(str(tmp_path / "tool.exr"))
    assert tool_channels == channels and image_bytes(tool_image) == image_bytes(image)
    phongcl.save_image(image, str(tmp_path / "python.exr"))
    assert (tmp_path / "python.exr").read_bytes() == (tmp_path / "tool.exr").read_bytes()


def test_image_is_a_view_over_the_librarys_image(tmp_path, context, scene, arrays):
    result = context.shade(phongcl.GBuffer(**arrays), scene, aov=True)
    image = result.image
    assert not image.flags.owndata and type(image.base).__name__ == "_Image"
    assert image.strides == (WIDTH * 4, 4, HEIGHT * WIDTH * 4)  # plane after plane
    values = image.copy()
    del result  # the array keeps the library's image alive
    assert image_bytes(image) == image_bytes(values)
    # save_image writes the library's image itself; a copy needs the channel names.
    phongcl.save_image(image, str(tmp_path / "view.exr"))
    with pytest.raises(phongcl.Error, match="12 channels need their names"):
        phongcl.save_image(values, str(tmp_path / "copy.exr"))
    assert not (tmp_path / "copy.exr").exists()
    names = phongcl.load_image(str(tmp_path / "view.exr"))[1]
    phongcl.save_image(values, str(tmp_path / "copy.exr"), channels=names)
    assert (tmp_path / "copy.exr").read_bytes() == (tmp_path / "view.exr").read_bytes()


def test_blender_exr_through_load_gbuffer(tmp_path, context, scene, arrays):
    if not BLENDER_EXR:
        pytest.skip("PHONGCL_BLENDER_EXR (set by ctest) is not set")
    expected = context.shade(phongcl.GBuffer(**arrays), scene)
    phongcl.save_gbuffer(phongcl.GBuffer(**arrays), str(tmp_path / "plain.exr"))
    done = subprocess.run([BLENDER_EXR, tmp_path / "plain.exr", tmp_path / "blender.exr"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    g = phongcl.load_gbuffer(str(tmp_path / "blender.exr"), scene)
    assert g.shape == (HEIGHT, WIDTH) and g.colour_passes == ["DiffCol"]
    assert g.name == str(tmp_path / "blender.exr")
    got = context.shade(g, scene)
    assert image_bytes(got.image) == image_bytes(expected.image)
    # Without the scene's colour pass, the textured material cannot be shaded.
    with pytest.raises(phongcl.Error, match="DiffCol"):
        context.shade(phongcl.load_gbuffer(str(tmp_path / "blender.exr")), scene)


def test_blender_style_flipped_rgba_buffers(context, scene, arrays):
    # bpy's Image.pixels: RGBA floats, bottom row first; a view of them is a normal input.
    def blender_pixels(a):
        rgba = np.ones((HEIGHT, WIDTH, 4), dtype=np.float32)
        rgba[..., :3] = a[::-1]
        return rgba.reshape(-1)  # flat, as bpy gives it
    def view(flat):
        return flat.reshape(HEIGHT, WIDTH, 4)[::-1, :, :3]
    g = phongcl.GBuffer(positions=view(blender_pixels(arrays["positions"])),
                        normals=view(blender_pixels(arrays["normals"])),
                        material=arrays["material"],
                        colour_passes={"DiffCol": view(blender_pixels(arrays["colour_passes"]["DiffCol"]))})
    expected = context.shade(phongcl.GBuffer(**as_float32(arrays)), scene)
    assert image_bytes(context.shade(g, scene).image) == image_bytes(expected.image)


@pytest.mark.parametrize("change,message", [
    (lambda a: a.update(positions=a["positions"][..., 0]), r"^positions: expected an H x W x 3 array, got shape \(24, 40\)$"),
    (lambda a: a.update(positions=np.zeros((24, 40, 4))), r"^positions: expected an H x W x 3 array, got shape \(24, 40, 4\)$"),
    (lambda a: a.update(normals=a["normals"][:, :39]), r"^normals: shape \(24, 39, 3\) does not match the positions' 24 x 40$"),
    (lambda a: a.update(material=a["material"][..., None]), r"^material: expected an H x W array, got shape \(24, 40, 1\)$"),
    (lambda a: a.update(material=a["material"][:23]), r"^material: shape \(23, 40\) does not match"),
    (lambda a: a.update(colour_passes={"DiffCol": np.zeros((24, 40))}), r"^colour pass 'DiffCol': expected an H x W x 3"),
    (lambda a: a.update(normals=a["normals"].astype(np.complex64)), r"^normals: dtype complex64 is not a real number type$"),
    (lambda a: a.update(positions=np.full((24, 40, 3), "1")), r"^positions: dtype <U1 is not a real number type$"),
    (lambda a: a.update(material=a["material"] > 0), r"^material: dtype bool is not a real number type$"),
    (lambda a: a.update(positions=[[1, 2], [3]]), None),  # ragged: numpy's ValueError
])
def test_bad_arrays_are_refused_before_shading(arrays, change, message):
    change(arrays)
    with pytest.raises((phongcl.Error, ValueError), match=message) as refused:
        phongcl.GBuffer(**arrays)
    if message:
        assert refused.type is phongcl.Error and "\n" not in str(refused.value)


def test_errors_are_runtime_errors_with_the_librarys_message(context, scene, arrays):
    assert issubclass(phongcl.Error, RuntimeError)
    arrays["material"][3, 5] = 7  # beyond the scene's two materials
    with pytest.raises(phongcl.Error, match=r"gbuffer.*material index 7") as error:
        context.shade(phongcl.GBuffer(**arrays), scene)
    assert "\n" not in str(error.value)
    with pytest.raises(phongcl.Error, match="unknown culling"):
        context.shade(phongcl.GBuffer(**gbuffer_arrays()), scene, culling="sometimes")
    with pytest.raises(phongcl.Error, match="mode"):
        context.shade(phongcl.GBuffer(**gbuffer_arrays()), scene, mode="quick")
    with pytest.raises(phongcl.Error, match="none.exr"):
        phongcl.load_gbuffer("none.exr")


@pytest.mark.parametrize("change", [
    lambda k: k["materials"][0].update(colour=[1, 0, 0]),   # an unknown key
    lambda k: k.update(light=[]),                           # another, at the top
    lambda k: k["materials"][1].update(shininess=-1),       # outside the model's domain
    lambda k: k["lights"][0].update(intensity=[1, 1]),      # a vector's length
    lambda k: k["lights"][1].update(type="laser"),          # an unknown light type
    lambda k: k.update(materials=[]),                       # no material
])
def test_a_scene_dict_is_refused_with_the_files_message(tmp_path, change):
    keys = scene_keys()
    change(keys)
    path = write_scene(tmp_path / "bad.json", keys)
    with pytest.raises(phongcl.Error) as from_file:
        phongcl.load_scene(str(path))
    with pytest.raises(phongcl.Error) as from_dict:
        phongcl.Scene(keys)
    file_message = str(from_file.value)
    assert file_message.startswith(str(path) + ": ")
    assert str(from_dict.value) == "scene: " + file_message[len(str(path)) + 2:]
    with pytest.raises(phongcl.Error) as named:
        phongcl.Scene(keys, where="shot 12")
    assert str(named.value).startswith("shot 12: ")


def test_scene_dict_takes_numpy_values(context, arrays):
    keys = scene_keys()
    keys["observer"] = np.array([0.5, -3, 4])
    keys["materials"][0]["shininess"] = np.float32(32)
    a = phongcl.Scene(keys)
    b = phongcl.Scene(scene_keys())
    assert a.observer == b.observer and a.material_count == 2 and a.light_count == 3
    assert a.colour_passes == ["DiffCol"]
    g = phongcl.GBuffer(**arrays)
    assert image_bytes(context.shade(g, a).image) == image_bytes(context.shade(g, b).image)
    with pytest.raises(phongcl.Error, match="^scene: .*set"):
        phongcl.Scene({"observer": {1, 2, 3}})


def test_threads_shading_at_once_give_the_single_threaded_images(context, scene):
    modes = ["precise", "fast", "reference", "precise"]
    gbuffers = [phongcl.GBuffer(**gbuffer_arrays(seed)) for seed in range(len(modes))]
    alone = [image_bytes(context.shade(g, scene, mode=m).image) for g, m in zip(gbuffers, modes)]
    together = [None] * len(modes)
    def shade(i):
        for _ in range(3):
            together[i] = image_bytes(context.shade(gbuffers[i], scene, mode=modes[i]).image)
    threads = [threading.Thread(target=shade, args=(i,)) for i in range(len(modes))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert together == alone


def test_the_gil_is_released_while_shading(context):
    # With the switch interval out of reach, the main thread runs during the shade only if
    # the shade lets go of the GIL.
    y, x = np.mgrid[0:256, 0:256]
    positions = np.stack([x / 64.0, y / 64.0, np.zeros_like(x, dtype=float)], axis=-1)
    normals = np.broadcast_to([0.0, 0.0, 1.0], positions.shape)  # strides of 0: fine too
    g = phongcl.GBuffer(positions, normals)
    keys = scene_keys()
    keys["materials"] = keys["materials"][:1]
    keys["lights"] = [{"position": [i % 4, i // 4 % 4, 2], "intensity": [0.1, 0.1, 0.1]}
                      for i in range(256)]
    scene = phongcl.Scene(keys)
    state = {"inside": False, "seen": 0}
    def shade():
        state["inside"] = True
        context.shade(g, scene, mode="reference", culling="never")
        state["inside"] = False
    old = sys.getswitchinterval()
    sys.setswitchinterval(100)
    try:
        thread = threading.Thread(target=shade)
        thread.start()
        while thread.is_alive():
            time.sleep(0.001)  # lets the shading thread take the GIL
            state["seen"] += state["inside"]
        thread.join()
    finally:
        sys.setswitchinterval(old)
    assert state["seen"] >= 3


def test_compare_images(context, scene, arrays):
    g = phongcl.GBuffer(**arrays)
    reference = context.shade(g, scene, mode="reference").image
    fast = context.shade(g, scene, mode="fast").image
    error = phongcl.compare_images(fast, reference)
    assert 0 < error.max_relative <= 1e-3 and error.non_finite == 0
    assert error.worst_channel in ("R", "G", "B")
    assert phongcl.compare_images(reference, reference).max_relative == 0
    copy = np.ascontiguousarray(reference, dtype=np.float64)  # a copy, named R, G, B
    assert phongcl.compare_images(fast, copy).max_relative == error.max_relative
    with pytest.raises(phongcl.Error, match="^image: 4 channels need their names"):
        phongcl.compare_images(np.zeros((2, 2, 4)), reference)


def test_device_group_shade_to_exr_and_sequences(tmp_path, context, scene, arrays):
    g = phongcl.GBuffer(**arrays)
    one = context.shade(g, scene)
    group = phongcl.DeviceGroup([0, 0])  # two contexts on one device: two bands
    assert group.size == 2
    assert image_bytes(group.shade(g, scene).image) == image_bytes(one.image)
    assert sum(group.last_band_rows) == HEIGHT
    phongcl.save_image(one.image, str(tmp_path / "one.exr"))
    phongcl.shade_to_exr(group, g, scene, str(tmp_path / "banded.exr"), band_rows=32)
    assert (tmp_path / "banded.exr").read_bytes() == (tmp_path / "one.exr").read_bytes()
    phongcl.save_gbuffer(g, str(tmp_path / "g.exr"))
    write_scene(tmp_path / "s.json", scene_keys())
    phongcl.render_sequence(group, str(tmp_path / "g.exr"), str(tmp_path / "s.json"),
                            str(tmp_path / "o_%02d.exr"), first_frame=3, last_frame=4)
    for frame in (3, 4):
        assert (tmp_path / f"o_{frame:02d}.exr").read_bytes() == (tmp_path / "one.exr").read_bytes()


def test_devices_and_context(context):
    listed = phongcl.devices()
    assert listed and listed[context.device.index].name == context.device.name
    assert phongcl.Context(device=context.device.index).device.index == context.device.index
    with pytest.raises(phongcl.Error):
        phongcl.Context(device=len(listed) + 5)


def test_help_and_stubs_match_the_module():
    assert "mode='precise'" in phongcl.Context.shade.__doc__
    assert "float64, views" in phongcl.GBuffer.__init__.__doc__
    stubs = ast.parse((pathlib.Path(phongcl.__file__).parent / "_phongcl.pyi").read_text())
    named = set()
    for node in stubs.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            named.add(node.name)
            assert hasattr(phongcl._phongcl, node.name), node.name
            if isinstance(node, ast.ClassDef):
                for member in node.body:
                    name = getattr(member, "name", None) or getattr(getattr(member, "target", None), "id", None)
                    if name and name != "__init__" and node.name != "ShadeResult":
                        assert hasattr(getattr(phongcl, node.name), name), f"{node.name}.{name}"
                    if node.name == "ShadeResult" and name:
                        assert name in phongcl.ShadeResult._fields
    public = {n for n in dir(phongcl._phongcl) if not n.startswith("_")}
    assert public == named == set(phongcl.__all__)


def test_the_installed_package_imports(tmp_path):
    if not BUILD_DIR:
        pytest.skip("PHONGCL_BUILD_DIR (set by ctest) is not set")
    subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", tmp_path], check=True,
                   capture_output=True)
    found = list(tmp_path.glob("lib/python3*/*-packages/phongcl/_phongcl*.so"))
    assert len(found) == 1
    env = dict(os.environ, PYTHONPATH=str(found[0].parent.parent))
    done = subprocess.run([sys.executable, "-c", "import phongcl; print(phongcl.__file__); "
                           "print(len(phongcl.devices()))"], env=env, cwd=tmp_path, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(str(tmp_path)) and int(done.stdout.split()[-1]) >= 1


def test_the_docs_programs_run_as_written(tmp_path):
    # docs/python.md's two programs, on the spot-light demo's G-buffer in Blender's names.
    if not TOOL or not BLENDER_EXR:
        pytest.skip("PHONGCL_TOOL and PHONGCL_BLENDER_EXR (set by ctest) are not set")
    page = (pathlib.Path(__file__).parents[2] / "docs" / "python.md").read_text()
    programs = [block.split("\n", 1)[1] for block in page.split("```")[1::2]
                if block.startswith("python\n")]
    assert len(programs) == 2
    run_tool("demo", "--light-type", "spot", "--out", tmp_path / "demo.png",
             "--gbuffer-out", tmp_path / "g.exr", "--scene-out", tmp_path / "scene.json")
    subprocess.run([BLENDER_EXR, tmp_path / "g.exr", tmp_path / "blender.exr"], check=True)
    env = dict(os.environ, MPLBACKEND="Agg")
    for program, picture in zip(programs, ("shaded.png", "sweep.png")):
        done = subprocess.run([sys.executable, "-c", program], cwd=tmp_path, env=env,
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert (tmp_path / picture).stat().st_size > 10000
    shown = "<phongcl.GBuffer 'blender.exr' 800 x 500> ['R', 'G', 'B'] 184923 pixel-light pairs"
    assert f"`{shown}`" in page.replace("\n", " ")
    first = subprocess.run([sys.executable, "-c", programs[0]], cwd=tmp_path, env=env,
                           capture_output=True, text=True)
    assert first.stdout.strip() == shown
