"""The main() of every ccpp node, as ROS 2 Jazzy's demos write it, in one place."""

from typing import Callable, Optional, Sequence, Tuple, Type

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions


def run_node(make_node: Callable[[], object], name: str, args: Optional[Sequence[str]] = None,
             fatal_errors: Tuple[Type[BaseException], ...] = (),
             own_sigint: bool = False) -> None:
    """Init rclpy, build the node `name` with `make_node()`, spin it until shutdown, clean up.

    `fatal_errors` raised while building or spinning are logged as fatal and end the process
    with exit status 1 (a missing model file). With `own_sigint`, rclpy's SIGINT handler is
    off: SIGINT raises KeyboardInterrupt in spin and the node's destroy_node still runs with a
    live context (the planner sends its zero Twist there).
    """
    options = SignalHandlerOptions.NO if own_sigint else SignalHandlerOptions.ALL
    rclpy.init(args=args, signal_handler_options=options)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except fatal_errors as error:
        rclpy.logging.get_logger(name).fatal(str(error))
        raise SystemExit(1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT during start-up (numba compiling, a model loading) shut rclpy down under the
        # constructor: its next rclpy call fails. That is a requested stop, not an error.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
