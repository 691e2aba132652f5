FOLDER_MARKERS = ("meta/info.json",)
