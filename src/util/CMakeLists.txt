hrad_module(hrad_util Threads::Threads)
