"""Simulated vehicles for the model's own tests, without a link."""

from executive.sim.vehicle_model import Config, VehicleModel


def hovering(**params) -> VehicleModel:
    """A vehicle with ``params`` set, armed in GUIDED and hovering at 20 m after its climb."""
    m = VehicleModel(Config(gps_delay_s=0, prearm_s=0, boot_s=0))
    m.params.update(params)
    m.step(0.1)
    m.set_mode("GUIDED")
    m.arm()
    m.takeoff(20)
    m.step(15)
    return m
