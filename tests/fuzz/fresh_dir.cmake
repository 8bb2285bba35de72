# cmake -Ddir=PATH -P fresh_dir.cmake: PATH exists and is empty.
file(REMOVE_RECURSE "${dir}")
file(MAKE_DIRECTORY "${dir}")
