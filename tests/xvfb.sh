# xvfb.sh — sourced by the shell tests that open windows: xvfb_start starts
# a private virtual X display (the first free number from 90), exports
# DISPLAY and sets XPID; the caller kills XPID when done. Needs $T (a
# scratch folder) for the server's log.

# No session bus here: without this, D-Bus (used by SDL) may try to
# autolaunch one on the new display, which can stall the first window for
# tens of seconds.
export DBUS_SESSION_BUS_ADDRESS=disabled:
unset XDG_RUNTIME_DIR

xvfb_start() {
    XPID=""
    for tool in Xvfb xdotool; do
        command -v $tool >/dev/null || { echo "FAIL: $tool is not installed (make deps-test installs it)"; return 1; }
    done
    for n in $(seq 90 140); do
        [ -e /tmp/.X11-unix/X$n ] || [ -e /tmp/.X$n-lock ] && continue
        Xvfb :$n -screen 0 1024x768x24 -nolisten tcp >"$T/xvfb.log" 2>&1 &
        XPID=$!
        export DISPLAY=:$n
        i=0
        while [ $i -lt 50 ] && ! xdotool getmouselocation >/dev/null 2>&1; do sleep 0.1; i=$((i + 1)); done
        xdotool getmouselocation >/dev/null 2>&1 && return 0
        kill $XPID 2>/dev/null
        XPID=""
    done
    echo "FAIL: cannot start Xvfb"
    return 1
}
