function varargout = version(varargin)
% VERSION  Octave stand-in for the two calls YALMIP makes of MATLAB's version.
%
% YALMIP's solvers/definesolvers.m takes the first five characters of
% version('-release'), which is empty on Octave, and fails there ("index (5): out
% of bound"). It only labels the MATLAB toolbox solvers LINPROG and QUADPROG with
% it. This file, first on the path when peer_yalmip.py runs Octave, answers
% version('-release') with a placeholder release and version() with Octave's
% version, so that YALMIP runs unchanged. Any other call is refused, not guessed.
  if nargin == 1 && strcmp(varargin{1}, '-release')
    varargout{1} = '0000a';
  elseif nargin == 0
    varargout{1} = OCTAVE_VERSION;
  else
    error('tsfuzzy compat version.m: only version() and version(''-release'') are served');
  end
end
