# io: what every part shares and nothing physical: parameter input, stations, JSON, receiver
# files (HDF5/CSV), ParaView output of hexahedral cells.
add_library(blastfield_io STATIC parameters.cc json.cc stations.cc receiver_output.cc vtu.cc
            time_function.cc number.cc text_file.cc msh_file.cc)
blastfield_target(blastfield_io)
