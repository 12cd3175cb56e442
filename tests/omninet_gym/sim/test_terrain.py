"""The rough terrain: the height field MuJoCo collides with is the surface the torch lookups read."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch
from omninet_robots import get_robot

from omninet_gym.config import TerrainCfg
from omninet_gym.sim.terrain import prepare_terrain


def _rough_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(get_robot("go2").scene_path("rough", "unitree")))


@pytest.mark.parametrize("roughness", [0.04, 0.08])
def test_height_field_surface_is_the_lookup_surface(roughness):
    model = _rough_model()
    heights = prepare_terrain(model, TerrainCfg(type="rough", roughness=roughness), torch.device("cpu"))
    nrow, ncol = int(model.hfield_nrow[0]), int(model.hfield_ncol[0])
    surface = model.hfield_data.reshape(nrow, ncol) * model.hfield_size[0, 2]  # what MuJoCo collides with
    grid = heights.grid.numpy()
    assert surface.shape == grid.shape
    np.testing.assert_allclose(surface, grid, atol=1e-6)
    assert model.hfield_size[0, 2] == pytest.approx(grid.max())  # the field's top is the terrain's highest point
    assert grid.max() - grid.min() == pytest.approx(roughness, rel=1e-5)


def test_mujoco_collides_where_the_lookup_says():
    """A vertical ray onto the height field hits the ground at the lookup's height (rows, columns, scale agree)."""
    model = _rough_model()
    heights = prepare_terrain(model, TerrainCfg(type="rough", roughness=0.08), torch.device("cpu"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    floor = model.geom("floor").id
    rng = np.random.default_rng(0)
    xy = rng.uniform(-3.0, 3.0, size=(50, 2))
    geomid = np.zeros(1, dtype=np.int32)
    hit = []
    for x, y in xy:
        dist = mujoco.mj_ray(model, data, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
        assert geomid[0] == floor
        hit.append(1.0 - dist)
    np.testing.assert_allclose(hit, heights(torch.as_tensor(xy, dtype=torch.float32)).numpy(), atol=2e-3)


def test_roughness_over_the_scene_elevation_is_refused():
    with pytest.raises(ValueError, match="exceeds the height field's elevation"):
        prepare_terrain(_rough_model(), TerrainCfg(type="rough", roughness=0.5), torch.device("cpu"))
