# ModelPicture: a PNG picture of the model, drawn by gnuplot.
myodem_add_plugin(ModelPicture SOURCES model_picture.cc)
