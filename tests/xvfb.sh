# xvfb.sh — sourced by the shell tests that open windows: xvfb_start starts
# a private virtual X display (the first free number, which Xvfb picks), exports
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
    # -displayfd: the server itself takes the first free display number
    # (under its lock file) and writes it to fd 3 once it accepts clients.
    # Picking a number here and probing it raced when two viewer tests
    # started at once: the second found the first one's server answering
    # and drove the wrong windows. So the viewer tests may run side by side.
    for try in 1 2 3; do
        : >"$T/xvfb.display"
        Xvfb -displayfd 3 -screen 0 1024x768x24 -nolisten tcp 3>"$T/xvfb.display" >"$T/xvfb.log" 2>&1 &
        XPID=$!
        i=0
        while [ $i -lt 100 ] && ! [ -s "$T/xvfb.display" ] && kill -0 $XPID 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
        n=$(head -n 1 "$T/xvfb.display" 2>/dev/null)
        case $n in
        '' | *[!0-9]*) ;;
        *)
            export DISPLAY=:$n
            xdotool getmouselocation >/dev/null 2>&1 && return 0
            ;;
        esac
        kill $XPID 2>/dev/null
        XPID=""
    done
    echo "FAIL: cannot start Xvfb: $(tail -n 3 "$T/xvfb.log" 2>/dev/null)"
    return 1
}
