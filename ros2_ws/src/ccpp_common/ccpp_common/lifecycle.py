"""The lifecycle of ccpp's nodes (rclpy.lifecycle): configure, activate, deactivate, clean up.

`ManagedNode` keeps what `configure` makes (publishers, subscriptions, services, timers) and
destroys it on cleanup; `active` tells the callbacks whether to process anything. A node whose
`activate_on_start` parameter holds configures and activates itself at construction, as a plain
`ros2 run` expects; with it false, nav2's lifecycle_manager (or any client of the node's
lifecycle services) drives the transitions. A configuration error fails the configure
transition with the error logged; a node that activates itself raises it, so `run_node` stops
with the message.
"""

from typing import List, Optional, Tuple, Type

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer


class ManagedNode(LifecycleNode):
    """A lifecycle node whose subclasses implement `configure`, `activated` and `deactivated`."""

    CONFIGURATION_ERRORS: Tuple[Type[Exception], ...] = (ValueError, OSError)
    'Errors of `configure` that fail the transition instead of crashing the node.'

    def __init__(self, name: str, **kwargs) -> None:
        super().__init__(name, **kwargs)
        self.active = False
        self.configured = False
        self.made: List = []
        self.configure_error: Optional[Exception] = None

    def start_now(self) -> None:
        """Configure and activate now (no lifecycle manager); raise a configuration error."""
        self.trigger_configure()
        if self.configure_error is not None:
            raise self.configure_error
        self.trigger_activate()

    def make(self, entity):
        """Keep an entity `configure` made, for cleanup; return it."""
        self.made.append(entity)
        return entity

    # To implement ------------------------------------------------------------------------
    def configure(self) -> None:
        """Make everything the node needs to run (raise a CONFIGURATION_ERRORS on bad input)."""

    def activated(self) -> None:
        """Act on becoming active (the node processes its inputs from now on)."""

    def deactivated(self) -> None:
        """Act before going inactive, while `active` still holds: stop the robot here."""

    def cleaned_up(self) -> None:
        """Forget the configuration once what `configure` made is destroyed."""

    # Transitions -------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.configure_error = None
        try:
            self.configure()
        except self.CONFIGURATION_ERRORS as error:
            self.configure_error = error
            self.get_logger().error(f'configure failed: {error}')
            self.destroy_made()
            return TransitionCallbackReturn.FAILURE
        self.configured = True
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self.get_logger().info('active')
        self.activated()
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.deactivated()
        self.active = False
        self.get_logger().info('inactive')
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.destroy_made()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.active:
            self.deactivated()
            self.active = False
        self.destroy_made()
        return TransitionCallbackReturn.SUCCESS

    def destroy_made(self) -> None:
        """Destroy what `configure` made and forget the configuration."""
        destroy = {Publisher: self.destroy_publisher, Subscription: self.destroy_subscription,
                   Service: self.destroy_service, Timer: self.destroy_timer}
        for entity in self.made:
            destroy[type(entity)](entity)
        self.made = []
        if self.configured:
            self.configured = False
            self.cleaned_up()
