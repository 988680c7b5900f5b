"""The Drive the robot panel's planner: K poses for the most accurate calibration.

"Plan poses" asks the engine's planner (``engine.plan.planning.plan_poses``) for K
poses within the workspace limits of its fields (translation mm, rotation deg,
maximum condition number, as ``plan --translation/--rotation/--max-condition``)
and the nominal's strokes, by its criterion (I or D, ``plan --criterion``), as
a job of the panel's worker (the planner takes seconds; ``usecases.plan`` plans
and writes, ``usecases.plan_prediction_words`` words the outcome), and writes them as
the SPEC poses CSV next to the journal (``usecases.session_files`` says where,
never over a session's record). The fields start from the workbench
preferences and store what was planned with.
"""

from ThreePlanesWorkbench.engine.plan import planning, workspace
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.output_paths import check_writable
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE
from ThreePlanesWorkbench.usecases import session_files
from ThreePlanesWorkbench.usecases.plan import plan_poses_to_files
from ThreePlanesWorkbench.usecases.plan_prediction_words import predicted_error_words


class PlanJobs:
    """Part of :class:`~.panel_robot.DriveRobotPanel`: Plan poses."""

    def workspace_limits(self):
        """``workspace.WorkspaceLimits`` of the fields and the nominal's strokes (InputError)."""
        return workspace.WorkspaceLimits(translation=self.translation_spin.value(),
                                         rotation=self.rotation_spin.value(),
                                         stroke=self.limits().stroke,
                                         max_condition=self.condition_spin.value())

    def plan_path(self):
        """Where the plan goes: next to the journal, named after it."""
        return session_files.plan_path_of(self._journal_path())

    def plan_poses(self, path=None):
        """Plan ``plan_count_spin`` poses on the worker, within :meth:`workspace_limits`, by
        the criterion chosen; write them to ``path`` (CSV, default :meth:`plan_path`).

        Never over a session's record: where the plan goes is
        :func:`session_files.plan_destination`'s (a new journal, put in the field, when the
        journal or its poses file exists)."""
        count = self.plan_count_spin.value()
        criterion = self.criterion_combo.currentData()
        moved = ""
        try:
            if path is None:
                destination = session_files.plan_destination(self._journal_path())
                if destination.note:
                    self.journal_edit.setText(destination.journal)
                    moved = " " + destination.note
                path = destination.poses
            # Document objects are read here, in the GUI thread, not by the worker.
            nominal = self.nominal()
            limits = self.workspace_limits()
            check_writable(path)
        except (InputError, OSError) as error:
            self._status(f"Not planned: {error}", ERROR_STYLE)
            return
        # What a plan succeeds with becomes the next panel's default (Edit > Preferences too).
        settings = {"PlanTranslation": limits.translation, "PlanRotation": limits.rotation,
                    "PlanMaxCondition": limits.max_condition,
                    "PlanCriterion": planning.CRITERIA.index(criterion)}
        within = (f"within \u00b1{limits.translation:g} mm, \u00b1{limits.rotation:g} deg, "
                  f"condition \u2264 {limits.max_condition:g}")

        def job(report):
            def progress(fraction, message):
                report("progress", (fraction, f"Planning {count} poses: {message}"))
            plan, _ = plan_poses_to_files(nominal, count, limits, path, criterion=criterion,
                                          progress=progress)
            error, bounded = predicted_error_words(plan, count)
            report("planned", (path, f"{count} poses planned ({plan.criterion}-optimal) "
                                     f"{within} into {path}; {error}.{moved}", bounded,
                                     settings))
        self.remember_journal(self.journal_edit.text().strip())
        self.worker.submit("plan poses", job)
        self.plan_button.setEnabled(False)  # until the worker's "idle" report

