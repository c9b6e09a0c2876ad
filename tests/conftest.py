"""Test-session set-up shared by every test file."""

import signal

# A job started in the background without job control (`make test &`) ignores SIGINT, one
# started by nohup ignores SIGHUP, and an ignored signal stays ignored across exec: the
# command-line processes the signal tests start would never see those signals. Restoring the
# default dispositions here (Python's handler for SIGINT) makes the children start with them,
# whatever started the tests.
for _sig, _handler in ((signal.SIGINT, signal.default_int_handler), (signal.SIGHUP, signal.SIG_DFL),
                       (signal.SIGTERM, signal.SIG_DFL)):
    if signal.getsignal(_sig) is signal.SIG_IGN:
        signal.signal(_sig, _handler)
