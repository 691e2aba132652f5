import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.stages import report_policy
from schemas.artefact import Artefact


def _ev(task, succ, subtasks=None):
    s = np.array(succ, bool)
    return Artefact("evaluation", 1, {"success": s, "progress": s.astype(np.float32) * 0.5 + 0.25},
                    {"task": task, "trials": len(s), "subtasks": subtasks or {}})


def test_report_tables_json_markdown_png():
    ins = {
        "evaluate_base": {"d1": _ev("press_button", [0, 0, 1, 0]), "d2": _ev("cook", [0, 0, 0, 0], {"slide_pot": 1})},
        "evaluate_hand": {"d1": _ev("press_button", [1, 1, 1, 0]), "d2": _ev("cook", [1, 0, 1, 0], {"slide_pot": 4})},
    }
    art = report_policy.run(report_policy.ReportPolicyParams(), ins)
    js = art.meta["json"]
    assert js["trials"] == 4
    assert js["success"] == {"base": {"press_button": 1, "cook": 0}, "hand": {"press_button": 3, "cook": 2}}
    assert js["subtasks"]["hand"] == {"slide_pot": 4} and js["progress"]["hand"]["press_button"] == 0.625
    md = art.meta["markdown"]
    assert "| press_button | 1/4 | 3/4 |" in md and md.index("press_button") < md.index("| cook")
    assert "| **mean %** | 12 | 62 |" in md
    assert art.arrays["png"][:8].tobytes() == b"\x89PNG\r\n\x1a\n"
    Artefact.from_bytes(art.to_bytes())  # JSON-able meta


def test_report_bad_inputs():
    with pytest.raises(StageError, match="no evaluations"):
        report_policy.run(report_policy.ReportPolicyParams(), {"evaluate_hand": {}})
    ins = {"evaluate_hand": {"a": _ev("cook", [1, 0]), "b": _ev("press_button", [1, 0, 1])}}
    with pytest.raises(StageError, match="different trial counts"):
        report_policy.run(report_policy.ReportPolicyParams(), ins)
