"""The control log follows LOG_DISARMED as ArduPilot's does: by default no rows while disarmed."""

import asyncio

import pytest
from helpers import free_port

from autopilot.runtime.app import Autopilot
from autopilot.runtime.loop import WallClock
from autopilot.runtime.settings import load_app_config, with_overrides


@pytest.mark.parametrize("log_disarmed,rows", [(0, 0), (1, 25)])
def test_disarmed_ticks_are_logged_only_with_log_disarmed(tmp_path, log_disarmed, rows):
    cfg = load_app_config()
    cfg = with_overrides(
        cfg,
        gcs=(f"udpin:127.0.0.1:{free_port()}",),
        nav=f"udpin:127.0.0.1:{free_port()}",
        can_interface="virtual",
        can_channel=f"log-disarmed-{log_disarmed}",
        can_options={},
        state_dir=tmp_path / "state",
        log_dir=tmp_path / "logs",
        params=cfg.params.replace(LOG_DISARMED=log_disarmed),
    )

    async def run():
        clock = WallClock()
        app = Autopilot(cfg, clock)
        await app.start()
        try:
            for k in range(25):
                app.step(100.0 + 0.02 * k)
            assert not app.endpoint.vehicle.armed
            return app.control_log.counters["rows"]
        finally:
            await app.close()
            clock.close()

    assert asyncio.run(run()) == rows
