"""The notebook face: a scene run from a dict or a file, its rows as typed records.

:func:`run_scene` checks a scene exactly as ``sphsym run`` does (the dict is read by
:func:`sphsym.api.scene.load_data`, nothing is written to disk) and returns a
:class:`SceneResult`: typed :class:`Row` records, ``.to_pandas()`` (pandas is the optional
extra ``sphsym[notebook]``), an HTML table for Jupyter and ``.figure()``, a matplotlib
Figure that Jupyter shows inline.
"""

from __future__ import annotations

import html
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from sphsym.api import scene as scenes
from sphsym.api.result import html_number, html_table
from sphsym.api.scene import Row
from sphsym.apps.figures import figure_of_rows
from sphsym.errors import InputError

if TYPE_CHECKING:
    import pandas  # for the annotations only: no import at run time
    from matplotlib.figure import Figure  # (the same)

#: Rows shown by :meth:`SceneResult._repr_html_` (the DataFrame has them all).
HTML_ROWS = 20
#: Where a dict scene's name appears in messages (a file's messages name its path).
DICT_SOURCE = "<dict>"
PANDAS_MISSING = "pandas is not installed; pip install 'sphsym[notebook]'"


class SceneResult:
    """What :func:`run_scene` returns: the scene and its rows.

    Attributes
    ----------
    scene : Scene
        The checked scene.
    rows : list of Row
        One frozen :class:`sphsym.api.scene.Row` per (point, convention, component, quantity), in the order of
        ``sphsym run``'s table.
    """

    def __init__(self, scene: scenes.Scene, rows: list[Row]) -> None:
        self.scene = scene
        self.rows = rows

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        return f"<SceneResult {self.scene.name}: {len(self.rows)} rows>"

    def to_pandas(self) -> pandas.DataFrame:
        """The rows as a DataFrame: the certified strings ``value`` and ``error_bound`` beside
        the numeric ``value_float`` and ``error_float``.

        Raises
        ------
        InputError
            When pandas is not installed (it is the optional extra ``sphsym[notebook]``).

        Example
        -------
        >>> import sphsym
        >>> df = sphsym.run_scene({"shape": {"preset": "sphere", "parameters": {}}}).to_pandas()  # doctest: +SKIP
        >>> list(df["value_float"].round(6))  # doctest: +SKIP
        [-0.666667, -0.666667, -0.666667, -0.666667]
        """
        try:
            import pandas as pd  # lazy and optional: 1.8 s (-X importtime); only to_pandas() needs it
        except ImportError:
            raise InputError(PANDAS_MISSING) from None
        return pd.DataFrame([r.as_dict() for r in self.rows])

    def _repr_html_(self) -> str:
        """The first :data:`HTML_ROWS` rows as an HTML table (every cell escaped)."""
        params = list(self.scene.grid[0])
        header = [*params, "convention", "component", "quantity", "value", "error bound", "method", "status"]
        body = []
        for r in self.rows[:HTML_ROWS]:
            bound = html_number(r.error_bound) if r.error_bound else ""
            body.append([*(html.escape(r.point[k]) for k in params), html.escape(r.convention),
                         html.escape(r.component), html.escape(r.quantity), f"<code>{html.escape(r.value)}</code>",
                         ("&plusmn; " + bound) if bound else "", html.escape(r.method),
                         "rigorous" if r.rigorous else "estimate"])
        more = len(self.rows) - HTML_ROWS
        caption = (f"<p>Scene <b>{html.escape(self.scene.name)}</b>: profile {html.escape(self.scene.profile.name)}, "
                   f"{html.escape(self.scene.shape_text)}; {len(self.rows)} rows"
                   + (f" ({more} more in <code>.to_pandas()</code>)" if more > 0 else "") + "</p>")
        return caption + html_table(header, body, raw=True)

    def figure(self, axis: str | None = None) -> Figure:
        """One panel per (quantity, component) against ``axis`` (default: the first parameter given
        as a list), one line per convention: a matplotlib Figure, shown inline by Jupyter.

        Raises
        ------
        InputError
            When the scene has no parameter given as a list (nothing to draw against), or
            ``axis`` is not one of its parameters.

        Example
        -------
        >>> import sphsym
        >>> scene = {"shape": {"preset": "paper-ellipsoid", "parameters": {"omega": ["1", "2"]}}}
        >>> sphsym.run_scene(scene).figure().axes[0].get_xlabel()  # doctest: +SKIP
        'omega'
        """
        params = list(self.scene.grid[0])
        axis = axis if axis is not None else self.scene.figure_axis
        if axis is None:
            raise InputError(f"scene {self.scene.name}: a figure needs a parameter given as a list (its x axis)")
        if axis not in params:
            raise InputError(f"scene {self.scene.name}: axis {axis!r} is not a parameter of the scene; accepted: "
                             f"{', '.join(params) or 'none'}")
        title = f"{self.scene.name}: profile {self.scene.profile.name}, {self.scene.shape_text}"
        fig = figure_of_rows(self.rows, axis, title)
        _inline_display(type(fig))
        return fig


def _inline_display(kind: type) -> None:
    """Inside IPython, let a Figure made without pyplot show as a PNG (as ``%matplotlib inline``
    does for pyplot's); a formatter the user registered is kept."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    if shell is None:
        return
    png = shell.display_formatter.formatters.get("image/png")
    if png is None:
        return
    try:
        png.lookup_by_type(kind)
    except KeyError:
        from IPython.core.pylabtools import print_figure  # optional: inside IPython only

        png.for_type(kind, lambda fig: print_figure(fig, "png"))


def run_scene(scene: Mapping | str | Path, *, workers: int | None = None) -> SceneResult:
    """Run a scene given as a dict (the TOML file's tables as Python data) or as a file.

    A dict is checked like a file (the same messages, naming ``<dict>`` instead of a path;
    relative paths resolve against the current folder) and nothing is written to disk.
    A scene that names user code ([kernel]) is refused, as by ``sphsym run``.

    Parameters
    ----------
    scene : dict, str or Path
        The scene's keys, or the path of a scene file.
    workers : int, optional
        Processes for a large grid (default: every core), as :func:`sphsym.api.scene.compute`.

    Returns
    -------
    SceneResult

    Raises
    ------
    InputError
        For a malformed scene (one message naming the key).

    Example
    -------
    >>> import sphsym
    >>> res = sphsym.run_scene({"profile": "wendland-c2", "components": ["x"], "conventions": ["consistent"],
    ...                         "digits": 10, "shape": {"preset": "paper-ellipsoid", "parameters": {"omega": "2"}}})
    >>> [(r.convention, r.quantity, r.component, r.value) for r in res.rows]
    [('consistent', 'dv', 'x', '-0.6666666667')]
    """
    if isinstance(scene, Mapping):
        loaded = scenes.load_data(dict(scene), DICT_SOURCE, Path.cwd().resolve())
        source = DICT_SOURCE
    elif isinstance(scene, (str, Path)):
        source = str(scene)
        loaded = scenes.load(source)
    else:
        raise InputError(f"run_scene takes a dict or the path of a scene file, not {type(scene).__name__}")
    if loaded.user_kernel is not None:
        raise InputError(f"scene {source} names user code ([kernel]); check it with sphsym check-kernel "
                         "--allow-code")
    return SceneResult(loaded, scenes.compute(loaded, workers=workers))


__all__ = ["HTML_ROWS", "PANDAS_MISSING", "Row", "SceneResult", "run_scene"]
