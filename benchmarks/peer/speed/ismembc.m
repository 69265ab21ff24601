function members = ismembc(a, b)
% ISMEMBC  Octave stand-in for MATLAB's internal ismembc (membership in a sorted set).
%
% YALMIP's extras/ismembcYALMIP.m tries MATLAB's ismembc and falls back to ismember
% in a catch; on Octave the failed call costs about 30 ms each time (the error's
% search of the path), most of YALMIP's time on small problems. YALMIP's own comment
% there advises Octave users to call ismember instead; this file does that without
% changing YALMIP: ismember gives the same logical array for a sorted b.
  members = ismember(a, b);
end
