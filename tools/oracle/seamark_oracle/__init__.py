"""seamark's reference oracle: OpenCV 4.14 computes the golden files seamark is tested against."""
