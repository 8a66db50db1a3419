"""The window's engine parameters (mixin): what each job runs, and Device → Engine parameters….

The engine box holds a name ("default", "vqf", …); the parameters the user set live beside it in
``settings.engine_params`` (engine name → {parameter: value}). :meth:`engine_spec` joins the two
into the spec every job, the live pipeline and the scores are given ("vqf:tauMag=15"), so a
setting holds wherever that engine runs: live, on a loaded log, as the compared engine, in the
scores and in a saved report.
"""

from __future__ import annotations

from app.gui import backend


class EngineTuning:
    """Parameters per engine, applied live and on the loaded log (mixin of the main window)."""

    def engine_spec(self, choice: str | None = None, offline: bool = False) -> str:
        """The spec to run for ``choice`` (default: the engine box's), live (``offline`` False) or
        on a loaded log, with the parameters set for it (backend.engine_spec_for)."""
        return backend.engine_spec_for(choice or self.settings.engine, self.settings.engine_params, offline)

    def edit_engine_parameters(self):
        """Open Device → Engine parameters… on the engine in use; OK puts the values in force."""
        from app.gui.engine_parameters_dialog import EngineParametersDialog
        from core.fusion import ENGINES

        current = backend.engine_to_tune(self.settings.engine, offline=self.mode == "replay")
        dialog = EngineParametersDialog({name: cls.parameters for name, cls in ENGINES.items()},
                                        self.settings.engine_params, current,
                                        {name: cls.description for name, cls in ENGINES.items()}, self)
        dialog.accepted.connect(lambda: self.set_engine_params(dialog.values_by_engine()))
        self.engine_params_dialog = dialog
        dialog.open()
        return dialog

    def set_engine_params(self, params_by_engine: dict) -> None:
        """Put ``params_by_engine`` (engine name → {parameter: value}) in force: the live
        pipeline starts again and the loaded log is processed again when their engine's
        parameters changed; compared engines are computed again when shown."""
        live_before, replay_before = self.engine_spec(offline=False), self.engine_spec(offline=True)
        self.settings.engine_params = {name: dict(values) for name, values in params_by_engine.items() if values}
        self.save_settings()
        if self.mode == "live" and self.engine_spec(offline=False) != live_before:
            self.pipeline = self._new_live_pipeline()
        elif self.mode == "replay" and self.loaded is not None:
            self.engine_params_changed(main_changed=self.engine_spec(offline=True) != replay_before)
        self._update_pipeline_label()
        changed = ", ".join(backend.engine_spec_for(name, self.settings.engine_params, True)
                            for name in self.settings.engine_params) or "every engine on its defaults"
        self.statusBar().showMessage(f"Engine parameters: {changed}", 5000)
