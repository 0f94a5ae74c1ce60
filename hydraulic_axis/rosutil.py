"""Small rclpy pieces the nodes share: subscriptions whose messages are taken by hand.

At 1 kHz the executor's per-callback cost (tens of µs in Jazzy's rclpy) dominates a node's CPU.
The plant, the valve node, the recorder and the test observer therefore put their hot
subscriptions into a :class:`ManualCallbackGroup` — the executor never runs them — and take the
queued messages themselves with ``subscription.handle.take_message(msg_type, raw)``, the call the
executor itself makes.
"""

from rclpy.callback_groups import CallbackGroup


class ManualCallbackGroup(CallbackGroup):
    """Callback group the executor never waits on: its messages are taken by hand."""

    def can_execute(self, entity):
        return False

    def beginning_execution(self, entity):
        return False

    def ending_execution(self, entity):
        pass


class SubscriptionWaiter:
    """Block (GIL released) until a subscription has a message, without an executor.

    rclpy (Jazzy) has no public wait set; this uses the binding's ``WaitSet`` that rclpy's own
    executor uses, in one place.
    """

    def __init__(self, subscription, context):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        self._sub = subscription
        self._wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, context.handle)

    def wait(self, timeout):
        """True when a message is ready within ``timeout`` [s]."""
        ws = self._wait_set
        with self._sub.handle:
            ws.clear_entities()
            ws.add_subscription(self._sub.handle)
            ws.wait(int(timeout * 1e9))
            return bool(ws.get_ready_entities('subscription'))


def init_with_stop_event(args=None):
    """``rclpy.init`` without rclpy's signal handlers; SIGINT and SIGTERM set the returned Event.

    rclpy's handlers shut the context down at once; the nodes instead end their loops, drain,
    close files and log their statistics with a valid context, then exit with status 0.
    """
    import signal
    import threading

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    return stop
