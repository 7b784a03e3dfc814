"""Inputs shared by the Python tests: a small G-buffer as numpy arrays and its scene."""

import numpy as np
import pytest

import phongcl

HEIGHT, WIDTH = 24, 40


def scene_keys():
    """Two materials (one textured by a DiffCol pass) and the three light types."""
    return {
        "observer": [0.5, -3, 4],
        "background": [0.1, 0.2, 0.3],
        "materials": [
            {"ambient": [0.05, 0.05, 0.05], "diffuse": [0.6, 0.2, 0.2],
             "specular": [0.4, 0.4, 0.4], "shininess": 32},
            {"name": "textured", "ambient": [0.1, 0.1, 0.1], "diffuse": [1, 1, 1],
             "specular": [0.2, 0.2, 0.2], "shininess": 0, "diffuse_pass": "DiffCol"},
        ],
        "lights": [
            {"position": [1, 1, 2], "intensity": [1, 0.9, 0.8]},
            {"type": "spot", "position": [-1, 0, 3], "direction": [0.2, 0, -1],
             "intensity": [2, 2, 2], "outer_cone_angle": 0.6, "inner_cone_angle": 0.3,
             "attenuation": [1, 0.1, 0.05]},
            {"type": "directional", "direction": [0.3, 0.4, -1], "intensity": [0.3, 0.3, 0.5]},
        ],
    }


def gbuffer_arrays(seed=1):
    """float64 arrays: a bumpy sheet of positions, random unit normals facing +z, some
    background pixels (NaN position, zero normal, negative material), two materials."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    positions = np.stack([x / 8.0 - 2.5, y / 8.0 - 1.5, 0.1 * np.sin(x / 3.0) * np.cos(y / 5.0)],
                         axis=-1)
    positions += rng.normal(0, 1e-3, positions.shape)
    normals = rng.normal(0, 0.3, (HEIGHT, WIDTH, 3)) + [0, 0, 1]
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    material = (x + y) % 2
    positions[0, 0] = np.nan
    normals[1, 1] = 0
    material[2, 2] = -1
    diffcol = rng.uniform(0, 1, (HEIGHT, WIDTH, 3))
    return {"positions": positions, "normals": normals, "material": material,
            "colour_passes": {"DiffCol": diffcol}}


@pytest.fixture(scope="session")
def context():
    return phongcl.Context()


@pytest.fixture(scope="session")
def scene():
    return phongcl.Scene(scene_keys())


@pytest.fixture()
def arrays():
    return gbuffer_arrays()


def as_float32(arrays):
    """The same G-buffer with every real array as contiguous float32 (material as int32)."""
    return {"positions": arrays["positions"].astype(np.float32),
            "normals": arrays["normals"].astype(np.float32),
            "material": arrays["material"].astype(np.int32),
            "colour_passes": {k: v.astype(np.float32) for k, v in arrays["colour_passes"].items()}}


def image_bytes(image):
    """An image's values as bytes, so that equality is bit for bit (NaN, -0 included)."""
    assert image.dtype == np.float32
    return np.ascontiguousarray(image).tobytes()
