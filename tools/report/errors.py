"""The one exception a user can cause: it reaches the command line as 'error: ...' and exit code 2."""


class ReportError(Exception):
    pass
