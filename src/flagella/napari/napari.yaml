name: flagella
display_name: flagella
visibility: public
contributions:
  commands:
    - id: flagella.get_reader
      python_name: flagella.napari._reader:get_reader
      title: Open a recording or a tracking with flagella
    - id: flagella.track_widget
      python_name: flagella.napari._widgets:TrackWidget
      title: Track a tethered cell
    - id: flagella.correct_widget
      python_name: flagella.napari._widgets:CorrectWidget
      title: Correct the tracking
    - id: flagella.analyse_widget
      python_name: flagella.napari._widgets:AnalyseWidget
      title: Analyse the tracking
  readers:
    - command: flagella.get_reader
      accepts_directories: true
      filename_patterns: ["*.tif", "*.tiff", "*.btf", "*.tf8", "*.avi", "*.mp4", "*.mov",
                          "*.mkv", "*.m4v", "*.wmv", "*.mpg", "*.mpeg", "*.webm", "*.ogv",
                          "*.flv", "*.mj2", "*.mts", "*.gif", "*.nd2", "*.cih", "*.cihx",
                          "*.mraw", "*.cine", "*.czi", "*.lif", "*.png", "*.jpg", "*.jpeg",
                          "*.bmp", "*.nc", "*.h5", "*.csv", "*.xyz", "*_coordX.txt",
                          "*_coordY.txt", "*_coordZ.txt"]
  widgets:
    - command: flagella.track_widget
      display_name: Track
    - command: flagella.correct_widget
      display_name: Correct
    - command: flagella.analyse_widget
      display_name: Analyse
