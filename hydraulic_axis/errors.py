"""The one exception type for mistakes a user can correct (bad file, bad argument, bad value).

Command-line tools print its message as one line and exit with status 2; nodes log it and
refuse the request. Anything else escaping is a bug and keeps its traceback.
"""


class UserError(Exception):
    """A mistake in user input; the message says what was wrong, where, and what would be right."""
