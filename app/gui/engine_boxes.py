"""The toolbar's engine box and the Replay bar's compare box: the engines listed, and labelled.

Both list every engine by :func:`imuscope.core.session.backend.engine_label` (its name with the parameters
set on it); the compare box also keeps what a loaded log offers (its reference, other logs) and,
with the fusion package, the engine on its defaults. Filled after start-up, once the engine list
(which imports the fusion libraries) is known.
"""

from __future__ import annotations

from imuscope.app.gui.compare_choices import DEFAULTS_TRAIL, offered_by_the_log
from imuscope.core.session import backend


def fill(engine_box, compare_choice, add_compare_item, settings) -> None:
    """List the engines in both boxes, the engine box on ``settings.engine`` (the first engine when
    it is not one; ``settings.engine`` follows). ``add_compare_item(text, data)`` adds a compare
    box entry with its legend (``ReplayComparePart.add_compare_item``)."""
    names = backend.engine_names()
    engine_box.clear()
    for name in names:
        engine_box.addItem(backend.engine_label(name, settings.engine_params), name)
    index = engine_box.findData(settings.engine)
    if index < 0:
        index = 0
        settings.engine = engine_box.itemData(0)
    engine_box.setCurrentIndex(index)
    # the engines are listed anew; what a loaded log offered (its reference, other logs) stays
    offered = [
        (compare_choice.itemText(i), compare_choice.itemData(i))
        for i in range(compare_choice.count())
        if offered_by_the_log(compare_choice.itemData(i))
    ]
    compare_choice.clear()
    compare_choice.addItem("compare: none", "")
    for text, data in offered:
        add_compare_item(text, data)
    for name in names:
        add_compare_item(f"compare: {backend.engine_label(name, settings.engine_params)}", name)
    if len(names) > 1:  # the fusion package is there: engines have parameters
        add_compare_item("compare: the engine on its defaults", DEFAULTS_TRAIL)


def relabel(engine_box, compare_choice, params: dict) -> None:
    """Both boxes' engine texts again, after the engine parameters ``params`` (engine → {parameter: value}) changed."""
    for index in range(engine_box.count()):
        engine_box.setItemText(index, backend.engine_label(engine_box.itemData(index), params))
    engines = set(backend.engine_names())
    for index in range(compare_choice.count()):
        name = compare_choice.itemData(index)
        if name in engines:
            compare_choice.setItemText(index, f"compare: {backend.engine_label(name, params)}")
