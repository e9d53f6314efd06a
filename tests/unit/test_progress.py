"""One progress protocol (issue 19, section 5): every long computation reports
:class:`mplib.progress.Step`s, and the command line draws each stage as a bar."""

from mplib.progress import Step
from mplib.shell import Bars


class FakeBar:
    """The two calls of rich.progress.Progress that Bars makes, recorded."""

    def __init__(self):
        self.tasks: list[dict] = []

    def add_task(self, description, total=None):
        self.tasks.append({"description": description, "total": total, "completed": 0})
        return len(self.tasks) - 1

    def update(self, task, **fields):
        self.tasks[task].update(fields)


def test_each_stage_is_one_bar_with_its_label_note_and_counts():
    bar, finished = FakeBar(), []
    bars = Bars(bar, {"transitions": "placing and checking actions"}, on_item=finished.append)
    bars(Step("transitions", 0, 12))
    bars(Step("transitions", 5, 12))
    bars(Step("sweeps", 3))
    bars(Step("tasks", 1, 4, item="outcome", note="2 running"))
    assert bar.tasks == [
        {"description": "placing and checking actions", "total": 12, "completed": 5},
        {"description": "sweeps", "total": None, "completed": 3},
        {"description": "tasks: 2 running", "total": 4, "completed": 1},
    ]
    assert [s.item for s in finished] == ["outcome"]
