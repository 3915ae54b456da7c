"""The task panel's preview, computed by a ``freecadcmd`` child process so the GUI never blocks.

Why a process and not a thread: see :mod:`freecad_blend.features.preview_worker`. This side owns
the child (a ``QProcess``, so its output arrives through the event loop), writes the base shape
as a BREP for every request, and hands the triangles of the answer to the panel. At most one
request is in flight: a newer one supersedes it by killing its child (an OCCT computation cannot
be interrupted any other way); a standby child, started beforehand, takes the new request at
once. The children stay alive between requests.
"""

import json
import os
import shutil
import tempfile
import time

import FreeCAD as App
from PySide import QtCore

from freecad_blend.features.preview_worker import TAG

#: the Python line the child runs
WORKER_CODE = "import freecad_blend.features.preview_worker as w; w.main()"
_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

__all__ = ["PreviewProcess", "freecadcmd_path", "shared"]

_SHARED = None


def shared(on_answer):
    """The session's PreviewProcess, now answering to ``on_answer`` (the panel that opened last).

    The children outlive a panel, so that the next panel's first preview does not wait for a
    start-up; :meth:`PreviewProcess.release` stops what runs. They end with FreeCAD: their stdin
    closes and the worker's loop ends.
    """
    global _SHARED
    if _SHARED is None or _SHARED.closed:
        _SHARED = PreviewProcess(on_answer)
    else:
        _SHARED.cancel()
        _SHARED.on_answer = on_answer
    return _SHARED


def freecadcmd_path():
    """The console FreeCAD next to the running one (``bin/freecadcmd``), else on ``PATH``."""
    home = App.getHomePath()
    for name in ("freecadcmd", "FreeCADCmd", "freecadcmd.exe", "FreeCADCmd.exe"):
        path = os.path.join(home, "bin", name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    for name in ("freecadcmd", "FreeCADCmd"):
        path = shutil.which(name)
        if path:
            return path
    return None


class _Child:
    """One ``freecadcmd`` worker: its QProcess, whether it said ready, its unread output."""

    def __init__(self, program, on_line, on_exit):
        self.ready = False
        self.buffer = b""
        self.process = QtCore.QProcess()
        env = QtCore.QProcessEnvironment.systemEnvironment()
        paths = [_ROOT] + [p for p in env.value("PYTHONPATH", "").split(os.pathsep) if p]
        env.insert("PYTHONPATH", os.pathsep.join(paths))
        self.process.setProcessEnvironment(env)
        self.process.setProcessChannelMode(QtCore.QProcess.MergedChannels)
        self.process.readyReadStandardOutput.connect(lambda: self._read(on_line))
        self.process.finished.connect(lambda *_args: on_exit(self))
        self.process.start(program, ["-c", WORKER_CODE])

    def _read(self, on_line):
        self.buffer += bytes(self.process.readAllStandardOutput())
        *lines, self.buffer = self.buffer.split(b"\n")
        for raw in lines:
            line = raw.decode("utf-8", "replace")
            if line.startswith(TAG):
                on_line(self, json.loads(line[len(TAG) :]))

    def send(self, request):
        self.process.write(QtCore.QByteArray((json.dumps(request) + "\n").encode("utf-8")))

    def kill(self):
        self.process.kill()
        self.process.waitForFinished(1000)

    def close(self):
        self.process.closeWriteChannel()
        if not self.process.waitForFinished(2000):
            self.kill()

    @property
    def pid(self):
        return int(self.process.processId())


class PreviewProcess:
    """Runs preview requests in a child process; ``on_answer(answer, mesh)`` gets each result.

    ``answer`` is the worker's dict (``faces``, ``seconds``, ``propagated`` or ``error``) plus
    ``id`` (the request's serial) and ``elapsed`` (seconds from :meth:`request` to the answer);
    ``mesh`` is ``(points, triangles)`` numpy arrays, or None with an error.

    Two children are kept: the active one, and a standby already started, so that a request
    superseding a running one (whose child is killed) does not wait for a start-up.
    """

    def __init__(self, on_answer):
        self.on_answer = on_answer
        self.folder = tempfile.mkdtemp(prefix="blend-preview-")
        self.active = None  # the child that serves requests
        self.standby = None  # a started child that takes over when the active one is killed
        self.serial = 0
        self.pending = None  # the request waiting for the active child to be ready
        self.running = None  # the request the active child is computing
        self.started_at = None
        self.killed = 0  # requests superseded or cancelled while running
        self.starts = 0  # children started
        self.program = freecadcmd_path()
        self.closed = False

    @property
    def busy(self):
        """True while a request is waiting for or being computed by the child."""
        return self.pending is not None or self.running is not None

    @property
    def process(self):
        """The active child's QProcess (None before the first request)."""
        return self.active.process if self.active is not None else None

    def elapsed(self):
        return time.perf_counter() - self.started_at if self.started_at is not None else 0.0

    def warm_up(self, standby=True):
        """Start the child (and the standby) now, so that a preview does not wait for them."""
        if self.program is None:
            return
        if self.active is None:
            self.active = self._spawn()
        if standby and self.standby is None:
            self.standby = self._spawn()

    def request(self, shape, edges, radius, *, setback, setbacks, tolerance, deflection):
        """Compute the preview of these arguments; a request still running is superseded."""
        if self.busy:
            self._kill()
        self.serial += 1
        brep = os.path.join(self.folder, f"base-{self.serial}.brep")
        shape.exportBrep(brep)
        self.pending = {
            "id": self.serial,
            "brep": brep,
            "edges": edges,
            "radius": radius,
            "setback": setback,
            "setbacks": list(setbacks),
            "tolerance": tolerance,
            "deflection": deflection,
            "out": os.path.join(self.folder, f"preview-{self.serial}.npz"),
        }
        self.started_at = time.perf_counter()
        if self.program is None:
            self._fail("freecadcmd was not found next to FreeCAD or on PATH")
            return self.serial
        self.warm_up()
        if self.active.ready:
            self._send()
        return self.serial

    def cancel(self):
        """Stop the running request (its child is killed); nothing is reported for it."""
        if self.busy:
            self._kill()
        self.started_at = None

    def release(self, on_answer):
        """The panel answering to ``on_answer`` closes: stop its preview, keep the children."""
        if self.on_answer != on_answer:
            return  # a newer panel owns it now
        self.cancel()
        self.on_answer = _ignore
        for name in os.listdir(self.folder):  # the files of superseded requests
            os.remove(os.path.join(self.folder, name))

    def shutdown(self):
        """Stop the children and remove the temporary files."""
        self.pending = self.running = None
        self.started_at = None
        for child in (self.active, self.standby):
            if child is not None:
                child.close()
        self.active = self.standby = None
        self.closed = True
        shutil.rmtree(self.folder, ignore_errors=True)

    # ---- the children ---------------------------------------------------------------------

    def _spawn(self):
        self.starts += 1
        return _Child(self.program, self._line, self._exited)

    def _kill(self):
        """Drop the active child with whatever it computes; the standby takes over."""
        self.killed += 1
        self.pending = self.running = None
        child, self.active = self.active, self.standby
        self.standby = None
        if child is not None:
            child.kill()

    def _send(self):
        request, self.pending = self.pending, None
        self.running = request
        self.active.send(request)

    def _line(self, child, message):
        if message.get("ready"):
            child.ready = True
            if child is self.active and self.pending is not None:
                self._send()
            return
        if child is not self.active or self.running is None:
            return
        if message.get("id") == self.running["id"]:
            self._answer(message)

    def _answer(self, message):
        import numpy as np

        request, self.running = self.running, None
        message["elapsed"] = self.elapsed()
        self.started_at = None
        mesh = None
        if "error" not in message:
            with np.load(request["out"]) as data:
                mesh = (data["points"], data["triangles"])
            os.remove(request["out"])
        os.remove(request["brep"])
        self.on_answer(message, mesh)

    def _exited(self, child):
        if child is self.standby:
            self.standby = None
            return
        if child is not self.active:
            return  # killed by us
        # The active child died on its own (a crash inside OCCT): report it if it was working.
        self.active = None
        if self.busy:
            output = child.buffer.decode("utf-8", "replace").strip().splitlines()
            last = output[-1] if output else f"exit code {child.process.exitCode()}"
            self._fail(f"the preview process stopped ({last})")

    def _fail(self, reason):
        self.pending = self.running = None
        elapsed = self.elapsed()
        self.started_at = None
        self.on_answer({"id": self.serial, "error": reason, "elapsed": elapsed}, None)


def _ignore(answer, mesh):
    """The answer handler while no panel is open."""
