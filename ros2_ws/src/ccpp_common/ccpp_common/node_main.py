"""The main() of every ccpp node, as ROS 2 Jazzy's demos write it, in one place."""

import signal
import threading
from typing import Callable, Optional, Sequence, Tuple, Type

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


def run_node(make_node: Callable[[], object], name: str, args: Optional[Sequence[str]] = None,
             fatal_errors: Tuple[Type[BaseException], ...] = (),
             own_sigint: bool = False) -> None:
    """Init rclpy, build the node `name` with `make_node()`, spin it until shutdown, clean up.

    `fatal_errors` raised while building or spinning are logged as fatal and end the process
    with exit status 1 (a missing model file). With `own_sigint`, rclpy's SIGINT handler is
    off: SIGINT or SIGTERM ends the spin between two callbacks, and the node's destroy_node runs
    with a live context (the planner sends its zero Twist there). A KeyboardInterrupt raised
    inside rclpy's C code would surface as an unrelated RuntimeError, so none is raised.
    """
    options = SignalHandlerOptions.NO if own_sigint else SignalHandlerOptions.ALL
    rclpy.init(args=args, signal_handler_options=options)
    stop = threading.Event()
    if own_sigint:
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, lambda *_: stop.set())
    node = None
    try:
        node = make_node()
        if own_sigint:
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            while rclpy.ok() and not stop.is_set():
                executor.spin_once(timeout_sec=0.1)
        else:
            rclpy.spin(node)
    except fatal_errors as error:
        rclpy.logging.get_logger(name).fatal(str(error))
        raise SystemExit(1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok() and not stop.is_set():
            raise
        # SIGINT during start-up (numba compiling, a model loading) shut rclpy down under the
        # constructor: its next rclpy call fails. That is a requested stop, not an error.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
