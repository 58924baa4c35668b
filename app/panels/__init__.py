"""Live panels of the FusionNav window; each has one entry point `set_step(record)` and `clear()`.

Panels only show what a StepRecord carries (they never compute navigation); the main window binds
them to the SessionController's signals and calls `cleanup()` before closing.
"""

from app.panels.agpm_panel import AgpmPanel
from app.panels.histogram_panel import HistogramPanel
from app.panels.localization_panel import LocalizationPanel
from app.panels.method_panel import MethodPanel
from app.panels.metrics_panel import MetricsPanel
from app.panels.network_panel import NetworkPanel
from app.panels.parameters_panel import ParametersPanel
from app.panels.sensors_panel import SensorsPanel
from app.panels.training_panel import TrainingPanel

__all__ = ["AgpmPanel", "HistogramPanel", "LocalizationPanel", "MethodPanel", "MetricsPanel",
           "NetworkPanel", "ParametersPanel", "SensorsPanel", "TrainingPanel"]
