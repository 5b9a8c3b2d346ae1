# Source this: a throw-away FreeCAD user folder with sketchwb installed as an addon.
#
#   . tests/gui/fc_env.sh TMPDIR
#
# FreeCAD keeps its user data under $HOME (0.20: ~/.local/share/FreeCAD,
# ~/.config/FreeCAD; 1.x may add a version folder), so HOME points into TMPDIR
# (the XDG variables too) and FreeCAD itself is asked for its user data folder;
# Mod/sketchwb in it becomes a symbolic link to the repository, which FreeCAD
# then loads like an addon installed by the Addon Manager (package.xml, Init.py,
# InitGui.py).  The real ~/.local/share/FreeCAD and ~/.config/FreeCAD are not used.
# Exports: HOME, XDG_*, SKETCHWB_FC_USER_DATA (FreeCAD's user data folder).
_sketchwb_tmp="${1:?usage: . fc_env.sh TMPDIR}"
_sketchwb_root="${SKETCHWB_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
mkdir -p "$_sketchwb_tmp/home"
export HOME="$_sketchwb_tmp/home"
export XDG_DATA_HOME="$HOME/.local/share" XDG_CONFIG_HOME="$HOME/.config" XDG_CACHE_HOME="$HOME/.cache"
unset XDG_DATA_DIRS XDG_CONFIG_DIRS FREECAD_USER_HOME FREECAD_USER_DATA FREECAD_USER_TEMP
_sketchwb_uad="$_sketchwb_tmp/user-app-data.txt"
freecadcmd -c "import FreeCAD; open('$_sketchwb_uad', 'w').write(FreeCAD.getUserAppDataDir())" >/dev/null 2>&1
if [ ! -s "$_sketchwb_uad" ]; then
    echo "fc_env.sh: freecadcmd did not report its user data folder" >&2
    return 1 2>/dev/null || exit 1
fi
SKETCHWB_FC_USER_DATA="$(cat "$_sketchwb_uad")"
export SKETCHWB_FC_USER_DATA
case "$SKETCHWB_FC_USER_DATA" in
    "$_sketchwb_tmp"/*) ;;
    *) echo "fc_env.sh: FreeCAD's user folder $SKETCHWB_FC_USER_DATA is outside $_sketchwb_tmp" >&2
       return 1 2>/dev/null || exit 1 ;;
esac
mkdir -p "$SKETCHWB_FC_USER_DATA/Mod"
ln -sfn "$_sketchwb_root" "$SKETCHWB_FC_USER_DATA/Mod/sketchwb"
unset _sketchwb_tmp _sketchwb_root _sketchwb_uad
