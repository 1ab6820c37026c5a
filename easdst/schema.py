"""The physical instance: pydantic models of an instance file (SPEC section 3).

An instance file is JSON; its JSON Schema, ``easdst/data/instance.schema.json``, is generated
from these models (:func:`instance_json_schema`; ``python -m easdst.instance --write-schema``)
and a test checks that the shipped file is up to date.

Units are SI throughout the file: metres, seconds, kilograms, watts, watt-hours. Positions are
``{"x": m, "y": m}`` on the floor, origin at the bottom-left corner, x along the 20 m length.

Modelling decisions:

* The fleet is **homogeneous in motion and power** (one ``platform``: speeds, wheels, mass,
  power model, solar panel), because the compiled legs ``leg_energy[a, b]`` are per pair of
  nodes, not per robot. Robots differ in start position, battery capacity and initial charge.
* Orders are identified by ``id``; the order sequence of Eq 17 is increasing ``id``. Tasks are
  compiled in global order (order, then task id); see :mod:`easdst.compiled`.
* Field checks (types, signs, ranges) live here; checks that relate several fields (a pick point
  inside a shelf, an order without tasks, unknown ids) live in
  :func:`easdst.instance.check_instance`, so each error can name its exact path.
* **Numbers are checked before any integer conversion** (issue 16): NaN and Infinity are
  refused (``allow_inf_nan=False``; JSON has neither, Python's ``json`` reads them), ``true`` and
  ``false`` are not numbers, and every physical quantity has an upper bound far above any real
  warehouse (:data:`LIMITS`), so that the compiled integers (ds, mJ; int64) can never overflow
  and the error names the physical field (``orders[0].deadline_s``), not ``compiled.*``.
  Text fields must be encodable as UTF-8 (a lone surrogate cannot be printed).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from easdst import constants as K

SCHEMA_VERSION: Literal[1] = 1

#: Upper bounds of physical quantities (far above any real warehouse; see the module
#: docstring). A deadline of 1e9 s is 1e10 ds, a battery of 1e5 Wh is 3.6e11 mJ: int64 holds both
#: with room for sums over thousands of events.
LIMITS = {
    "length_m": 1e4,
    "floor_m": 1e3,
    "time_s": 1e9,
    "power_w": 1e6,
    "energy_wh": 1e5,
    "mass_kg": 1e4,
    "speed": 100.0,
    "id": 2**31 - 1,
    "grid_cells": 4_000_000,
}
Id = Annotated[int, Field(ge=0, le=LIMITS["id"])]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _plain_values(cls, value: Any, info: ValidationInfo) -> Any:
        """``true``/``false`` are not numbers; text must be encodable (no lone surrogate)."""
        name = info.field_name
        if isinstance(value, bool) and name and cls.model_fields[name].annotation is not bool:
            raise ValueError("must be a number, not true/false")
        if isinstance(value, str):
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                raise ValueError("holds a lone surrogate, which is not text") from None
        return value


class Point(_Model):
    """A position on the floor (m)."""

    x: float = Field(description="metres from the left wall")
    y: float = Field(description="metres from the bottom wall")


class Rect(_Model):
    """An axis-aligned rectangle: lower-left corner and size (m)."""

    x: float = Field(description="left edge (m)")
    y: float = Field(description="bottom edge (m)")
    width: float = Field(gt=0, le=LIMITS["length_m"], description="extent along x (m)")
    height: float = Field(gt=0, le=LIMITS["length_m"], description="extent along y (m)")


class Station(_Model):
    """A sorting station: a solid footprint and the point where robots drop their load."""

    id: Id
    footprint: Rect
    drop: Point = Field(description="where a robot stands to drop (must be free floor)")


class MapSpec(_Model):
    """The warehouse floor: walls at its border, shelves and stations as obstacles."""

    width: float = Field(gt=0, le=LIMITS["floor_m"], description="floor length along x (m)")
    height: float = Field(gt=0, le=LIMITS["floor_m"], description="floor width along y (m)")
    shelves: list[Rect] = Field(default_factory=list, description="solid shelf footprints")
    stations: list[Station] = Field(default_factory=list, description="sorting stations")
    clearance: float = Field(
        default=K.ROBOT_RADIUS_M,
        ge=0,
        le=100,
        description="distance kept between a robot's centre and any obstacle or wall (m)",
    )
    grid_cell: float = Field(
        default=0.1, gt=0, le=1.0, description="cell size of the occupancy and harvest grids (m)"
    )

    @model_validator(mode="after")
    def _grid_fits(self) -> MapSpec:
        cells = (self.width / self.grid_cell) * (self.height / self.grid_cell)
        if cells > LIMITS["grid_cells"]:
            raise ValueError(
                f"the occupancy grid would have {cells:.3g} cells, more than the limit of "
                f"{LIMITS['grid_cells']:,} (grid_cell)"
            )
        return self


class PowerModel(_Model):
    """Eq 25-28: P_r = P_s + P_standby + sum_wheels(s0 + s1 w^2 + s2 |w|) + s3 m (W)."""

    static_w: float = Field(
        default=K.STATIC_POWER_W, ge=0, le=1e4, description="mean static power P_s"
    )
    static_sd_w: float = Field(
        default=K.STATIC_POWER_SD_W,
        ge=0,
        le=1e4,
        description="standard deviation of P_s (simulator)",
    )
    standby_w: float = Field(default=K.STANDBY_POWER_W, ge=0, le=1e4, description="P_standby")
    sigma0: float = Field(default=K.SIGMA0_W, ge=0, le=1e4, description="W per active wheel")
    sigma1: float = Field(
        default=K.SIGMA1_W_S2, ge=0, le=1e4, description="W per (rad/s)^2 per wheel"
    )
    sigma2: float = Field(default=K.SIGMA2_W_S, ge=0, le=1e4, description="W per rad/s per wheel")
    sigma3: float = Field(default=K.SIGMA3_W_KG, ge=0, le=1e4, description="W per kg of total mass")
    wheels: int = Field(default=K.N_WHEELS, ge=1, le=16, description="active wheels N_w")


class SolarPanel(_Model):
    """The robot's photovoltaic panel (Eq 31)."""

    area_cm2: float = Field(default=K.PANEL_AREA_CM2, ge=0, le=1e6)
    efficiency: float = Field(default=K.PANEL_EFFICIENCY, ge=0, le=1)
    mppt: float = Field(default=K.MPPT_EFFICIENCY, ge=0, le=1, description="MPPT efficiency F")
    height_m: float = Field(default=K.PANEL_HEIGHT_M, ge=0, le=100, description="panel height")


class Platform(_Model):
    """The robot model shared by the fleet (TurtleBot3 burger by default)."""

    name: str = "turtlebot3-burger"
    speed: float = Field(
        default=K.SPEED_M_S, ge=1e-3, le=LIMITS["speed"], description="cruising speed v (m/s)"
    )
    omega: float = Field(
        default=K.OMEGA_RAD_S, ge=1e-3, le=LIMITS["speed"], description="turning speed (rad/s)"
    )
    max_speed: float = Field(default=K.MAX_SPEED_M_S, gt=0, le=LIMITS["speed"])
    max_omega: float = Field(default=K.MAX_OMEGA_RAD_S, gt=0, le=LIMITS["speed"])
    wheel_radius: float = Field(default=K.WHEEL_RADIUS_M, gt=0, le=10, description="m")
    axle_track: float = Field(default=K.AXLE_TRACK_M, gt=0, le=10, description="m")
    mass_kg: float = Field(
        default=K.ROBOT_MASS_KG, gt=0, le=LIMITS["mass_kg"], description="robot without payload"
    )
    power: PowerModel = Field(default_factory=PowerModel)
    panel: SolarPanel = Field(default_factory=SolarPanel)
    t_pick_s: float = Field(default=K.T_PICK_S, ge=0, le=1e5, description="time to pick a load (s)")
    t_drop_s: float = Field(default=K.T_DROP_S, ge=0, le=1e5, description="time to drop a load (s)")


class Bulb(_Model):
    """A ceiling light, a Lambertian emitter facing down."""

    x: float
    y: float
    lumens: float = Field(default=K.BULB_LUMENS, ge=0, le=1e8)


class ProfileStep(_Model):
    """From ``t_s`` on (until the next step), the light is multiplied by ``factor``."""

    t_s: float = Field(ge=0, le=LIMITS["time_s"])
    factor: float = Field(ge=0, le=1e6)


class Lighting(_Model):
    """The light the panels harvest (Eq 31)."""

    bulbs: list[Bulb] = Field(default_factory=list)
    ceiling_height_m: float = Field(default=K.CEILING_HEIGHT_M, gt=0, le=1e3)
    efficacy_lm_per_w: float = Field(
        default=K.LUMINOUS_EFFICACY_LM_W, gt=0, le=1e3, description="lumens per optical watt"
    )
    scale: float = Field(
        default=1.0,
        ge=0,
        le=1e9,
        description="multiplies all harvest (stronger or outdoor sources)",
    )
    ambient_w_m2: float = Field(
        default=0.0, ge=0, le=1e5, description="uniform extra irradiance, e.g. daylight (W/m^2)"
    )
    profile: list[ProfileStep] = Field(
        default_factory=list,
        description="piecewise-constant time profile of the light; empty means constant 1",
    )
    profile_period_s: float | None = Field(
        default=None,
        gt=0,
        le=LIMITS["time_s"],
        description="the profile repeats with this period (None: it holds)",
    )


class Robot(_Model):
    """One robot of the fleet."""

    id: Id
    start: Point
    battery_wh: float = Field(
        default=K.BATTERY_WH, gt=0, le=LIMITS["energy_wh"], description="E_max (Wh)"
    )
    initial_charge: float = Field(ge=0, le=1, description="E0 as a fraction of E_max")


class Task(_Model):
    """A pick-and-drop task: carry ``payload_kg`` from ``pick`` to ``drop``."""

    id: Id
    order: Id = Field(description="id of the order the task belongs to")
    pick: Point
    drop: Point
    payload_kg: float = Field(default=0.0, ge=0, le=LIMITS["mass_kg"])


class Order(_Model):
    """An order: a group of tasks with one deadline (Eq 15)."""

    id: Id
    deadline_s: float = Field(
        gt=0, le=LIMITS["time_s"], description="all tasks of the order end by then (s)"
    )


class Charger(_Model):
    """A charging station."""

    id: Id
    position: Point
    capacity: int = Field(default=K.CHARGER_CAPACITY, ge=1, le=1000, description="robots at once")
    power_w: float = Field(
        default=K.CHARGER_POWER_W, gt=0, le=LIMITS["power_w"], description="charging power (W)"
    )


class Instance(_Model):
    """One EASDST instance (SPEC section 3)."""

    format: Literal["easdst-instance"] = "easdst-instance"
    version: Literal[1] = SCHEMA_VERSION
    name: str
    description: str = ""
    seed: int | None = Field(default=None, description="generator seed, if generated")
    map: MapSpec
    platform: Platform = Field(default_factory=Platform)
    lighting: Lighting = Field(default_factory=Lighting)
    robots: list[Robot] = Field(min_length=1)
    tasks: list[Task] = Field(min_length=1)
    orders: list[Order] = Field(min_length=1)
    chargers: list[Charger] = Field(default_factory=list)
    ordered_orders: bool = Field(default=True, description="orders complete in sequence (Eq 17)")


def instance_json_schema() -> dict:
    """The JSON Schema of an instance file, generated from :class:`Instance`."""
    schema = Instance.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "https://easdst.invalid/instance.schema.json"
    return schema
