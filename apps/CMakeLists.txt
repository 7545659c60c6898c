add_subdirectory(teletune)
