"""Run sim_node, perception_node and planner_node as processes, as on a robot (no launch here).

Used by ccpp-demo and the end-to-end tests: each node is the installed executable, started with
--ros-args parameters, in the caller's ROS domain; `stop` interrupts them and waits.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
from typing import Dict, List, Optional

import yaml

EXECUTABLES = {'sim_node': 'ccpp_sim', 'perception_node': 'ccpp_perception',
               'planner_node': 'ccpp_planner', 'ccpp-play': 'ccpp_sim'}


def executable(name: str) -> str:
    """Return the installed executable of a node: install/<pkg>/lib/<pkg>/<name>, or on PATH."""
    package = EXECUTABLES[name]
    try:
        from ament_index_python.packages import get_package_prefix
        candidate = Path(get_package_prefix(package)) / 'lib' / package / name
        if candidate.is_file():
            return str(candidate)
    except (ImportError, LookupError, ValueError):
        pass
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f'{name} of {package} is not installed (source scripts/env.sh)')
    return found


def ros_arguments(parameters: Dict) -> List[str]:
    """Return --ros-args -p name:=value ... for a parameter dict."""
    arguments = ['--ros-args']
    for name, value in parameters.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        arguments += ['-p', f'{name}:={text}']
    return arguments


def load_config(path: Path) -> Dict[str, Dict]:
    """Read the closed-loop YAML: one mapping of parameters per node."""
    config = yaml.safe_load(Path(path).read_text()) or {}
    return {name: dict(config.get(name) or {}) for name in EXECUTABLES}


def start_nodes(config: Dict[str, Dict], log_dir: Path,
                env: Optional[Dict[str, str]] = None) -> Dict[str, subprocess.Popen]:
    """Start the three nodes with their parameters; their output goes to log_dir/<node>.log."""
    log_dir.mkdir(parents=True, exist_ok=True)
    processes = {}
    for name in ('sim_node', 'perception_node', 'planner_node'):
        log = open(log_dir / f'{name}.log', 'w')
        processes[name] = subprocess.Popen(
            [executable(name)] + ros_arguments(config.get(name, {})), stdout=log,
            stderr=subprocess.STDOUT, env=env or os.environ.copy())
    return processes


def stop_nodes(processes: Dict[str, subprocess.Popen], timeout: float = 10.0) -> Dict[str, int]:
    """Interrupt every node (planner last, so it sends its zero Twist), wait, return exit codes."""
    order = ['planner_node', 'perception_node', 'sim_node']
    for name in order:
        process = processes.get(name)
        if process and process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    return {name: process.returncode for name, process in processes.items()}
