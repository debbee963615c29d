"""Build the extension zip with Blender's own extension tool.

`python tools/build.py [--output-dir DIR]` (what `make build` runs) and `build_extension()`
(what tests/blender/conftest.py calls) do the same: fetch the wheels the manifest bundles
into wheels/ (only those missing; a platform wheel, e.g. rhino3dm's for Windows, is fetched for
the platform its file name names, whatever this machine is), run `blender_ext.py validate`,
then `blender_ext.py build`: one zip holding every platform's wheels (Blender installs the one
of the platform it runs on). The path of the zip is printed / returned.
"""
import argparse
import pathlib
import re
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "blender_manifest.toml"
REQUIREMENTS = ROOT / "requirements-dev.txt"
DIST = ROOT / "dist"
# A wheel file name: {distribution}-{version}(-{build})?-{python}-{abi}-{platform}.whl
WHEEL_NAME = re.compile(r"^(?P<name>[^-]+)-(?P<version>[^-]+)(-\d[^-]*)?-(?P<python>[^-]+)-"
                        r"(?P<abi>[^-]+)-(?P<platform>[^-]+)\.whl$")


class BuildError(RuntimeError):
    """A build step failed; the message says which one and why."""


def read_manifest():
    with MANIFEST.open("rb") as handle:
        return tomllib.load(handle)


def pinned_versions():
    """{normalised name: version} of the `name==version` lines of requirements-dev.txt."""
    pins = {}
    for line in REQUIREMENTS.read_text().splitlines():
        name, sep, version = line.split("#")[0].strip().partition("==")
        if sep:
            pins[normalise(name)] = version.strip()
    return pins


def normalise(name):
    return re.sub(r"[-_.]+", "_", name).lower()


def bundled_wheels(manifest):
    """(path, distribution name, version) of every wheel the manifest bundles."""
    wheels = []
    for entry in manifest.get("wheels", []):
        path = (ROOT / entry).resolve()
        match = WHEEL_NAME.match(path.name)
        if match is None:
            raise BuildError(f"blender_manifest.toml: wheels: {entry!r} is not a wheel file name")
        wheels.append((path, match["name"], match["version"]))
    return wheels


def check_pins(wheels):
    """The bundled wheels must be the versions the development venv tests against."""
    pins = pinned_versions()
    for path, name, version in wheels:
        pinned = pins.get(normalise(name))
        if pinned != version:
            raise BuildError(f"blender_manifest.toml bundles {name} {version} but "
                             f"requirements-dev.txt pins {pinned or 'nothing'}: make them agree")


def platform_options(file_name):
    """pip download's options for the wheel's own platform: none for a pure wheel (`none-any`),
    else --platform for each of its platform tags, --python-version, --implementation, --abi."""
    match = WHEEL_NAME.match(file_name)
    if match is None or match["platform"] == "any":
        return []
    python = match["python"]  # e.g. cp311
    options = [option for tag in match["platform"].split(".") for option in ("--platform", tag)]
    return options + ["--python-version", f"{python[2]}.{python[3:]}",
                      "--implementation", python[:2], "--abi", match["abi"]]


def fetch_wheels(wheels):
    """`pip download NAME==VERSION --no-deps --only-binary=:all:` (with platform_options)
    every bundled wheel that is not there yet."""
    for path, name, version in wheels:
        if path.exists():
            continue
        run([sys.executable, "-m", "pip", "download", "--quiet", f"{name}=={version}",
             "--no-deps", "--only-binary=:all:", *platform_options(path.name),
             "-d", str(path.parent)], f"fetching {path.name}")
        if not path.exists():
            raise BuildError(f"pip downloaded {name}=={version} but not as {path.name}")


def extension_tool():
    """Blender's extension command line tool, shipped inside the bpy module."""
    import bpy
    tool = pathlib.Path(bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli",
                        "blender_ext.py")
    if not tool.exists():
        raise BuildError(f"Blender's extension tool is not at {tool}")
    return tool


def run(command, step):
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"{step} failed ({result.returncode}):\n{result.stdout}{result.stderr}")
    return result.stdout


def validate(tool=None):
    run([sys.executable, str(tool or extension_tool()), "validate", str(ROOT)], "validate")


def build_extension(output_dir=DIST):
    """Fetch the wheels, validate and build; return the path of the zip."""
    manifest = read_manifest()
    wheels = bundled_wheels(manifest)
    check_pins(wheels)
    fetch_wheels(wheels)
    tool = extension_tool()
    validate(tool)
    output_dir = pathlib.Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    zip_path = output_dir / f"{manifest['id']}-{manifest['version']}.zip"
    run([sys.executable, str(tool), "build", "--source-dir", str(ROOT),
         "--output-filepath", str(zip_path)], "build")
    return zip_path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", default=str(DIST),
                        help="where the zip goes (default dist/)")
    args = parser.parse_args(argv)
    try:
        print(build_extension(args.output_dir))
    except BuildError as error:
        print(f"build: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
